"""The least fuel any strategy could burn on a cycle: a backward dynamic-programming bound on the
vehicle's own packed maps (issue 13, item 1).

:func:`optimal` packs the vehicle as a forward run would (the same engine, IVT, ISA, battery and
road-load tables, the same parameter array) and hands them to the compiled kernels of
:mod:`hevsim.controllers.optimal_kernels`:

* ``p1_ivt`` (the paper's hybrid): state SOC on a uniform grid; controls per step the engine
  mode (fuelled / fuel cut, dragged / stopped), the engine speed through the IVT ratio and the
  engine/ISA torque split; charge-sustaining (final SOC = initial) or a chosen final SOC;
* ``conventional_ivt`` (the baseline): no state; the least-fuel engine speed and mode at every
  step (the *backward baseline*);
* ``bev``: no freedom; the battery energy the cycle needs backwards;
* ``series``: state SOC; control per step the genset's electrical power (off, or a point of its
  best-efficiency line); the traction motor's demand backwards as ``bev``'s. No cost for a
  start and no minimum on/off time: a bound, which the forward strategy cannot reach;
* ``power_split``: state SOC; controls per step the engine mode (stopped, fuel cut or
  fuelled) and operating point (speed within MG1's speed window, torque up to full load); the
  lever's steady-state kinematics and torque balance give MG1's speed and torque, MG2 gives
  the rest of the ring torque (:mod:`hevsim.controllers.optimal_split_kernels`);
* ``p2_at``: state SOC; controls per step the gear (each gear whose shaft speed the machine,
  and with the engine on, the engine allow), K0 open (electric) or closed (engine fuel-cut or
  fuelled) and the engine/machine torque split; the converter taken locked (the bound
  ignores converter slip), the gearbox's efficiency per gear and spin loss as the plant's
  (:mod:`hevsim.controllers.optimal_p2_kernels`);
* ``conventional_at`` (stepped automatic, DCT or AMT, no battery): no state; control per step
  the gear, the lock-up (or launch) clutch locked or slipping, and the engine speed while it
  slips; the engine always runs (no idle stop). Per step the least fuel over them; with
  :attr:`OptimalSettings.shift_cost_kg` a gear change costs fuel and the gear becomes the
  state (a gear-sequence recursion; zero, the default, is the bound)
  (:mod:`hevsim.controllers.optimal_at_kernels`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..components.body_kernels import road_load_force
from ..controllers.optimal_kernels import (
    MODE_FUEL_CUT,
    MODE_FUELLED,
    MODE_OFF,
    dp_backward,
    dp_backward_starts,
    dp_forward,
    dp_forward_starts,
    soc_change_table,
    step_fuel_tables,
)
from ..core import layout as L
from ..cycles import DriveCycle, load_cycle
from ..errors import ConfigurationError
from ..fileio import atomic_output
from ..sim.config import SimulationConfig
from ..sim.pack import pack
from ..units import J_PER_KWH
from ..vehicles import VehicleConfig, load_vehicle

#: architectures the bound can grid
SUPPORTED = (
    "p1_ivt",
    "conventional_ivt",
    "bev",
    "series",
    "power_split",
    "p2_at",
    "conventional_at",
)

#: architectures whose bound can pay for its engine starts (OptimalSettings.paid_starts)
PAID_STARTS = ("p1_ivt", "series", "p2_at")

MODE_NAMES = {MODE_OFF: "off", MODE_FUELLED: "fuelled", MODE_FUEL_CUT: "fuel cut"}


@dataclass(frozen=True)
class OptimalSettings:
    """Grids of the bound.

    Attributes
    ----------
    soc_step : float
        SOC grid step [-] (default 0.0005: halving it changes the fuel by < 0.2 %, README)
    dt_s : float
        time step [s]; the cycle is resampled to it (linear)
    n_engine_speed : int
        engine-speed candidates between idle and the maximum speed, beside the lowest speed the
        top ratio allows
    n_isa_torque : int
        ISA torques per engine speed across the split that keeps the engine within full load
    power_step_w : float
        spacing of the ISA electrical power grid of the per-step fuel tables [W]
    soc_window : float
        half-width of the SOC grid around the initial SOC [-] (clipped to the battery's limits)
    shift_cost_kg : float
        fuel [kg] a gear change of a stepped gearbox costs in its recursion (default 0: the
        bound; a positive cost gives a gear sequence with fewer shifts, for a replay)
    paid_starts : bool
        ``p1_ivt``, ``series`` and ``p2_at`` (the power split refuses it): the engine's state
        (running or stopped) joins the SOC in the recursion, and every start draws from the
        battery the kinetic energy of the engine's shaft at its start speed
        (:func:`start_energy_j`): the least a start from rest can cost (no friction, no
        loss), so the bound stays a bound. Default False: starts are free (README, "The best
        possible")
    """

    soc_step: float = 0.0005
    dt_s: float = 1.0
    n_engine_speed: int = 80
    n_isa_torque: int = 41
    power_step_w: float = 100.0
    soc_window: float = 0.15
    shift_cost_kg: float = 0.0
    paid_starts: bool = False


@dataclass
class OptimalResult:
    """The bound on one vehicle and cycle: its fuel, its SOC trace and its decisions.

    Attributes
    ----------
    data : dict of name -> ndarray
        per step (length n_steps + 1 for ``time_s``, ``soc``, ``vehicle_speed_m_s``; n_steps
        for the decisions, which hold over [t_k, t_k+1)): ``fuel_rate_kg_s``,
        ``engine_speed_rad_s``, ``engine_torque_n_m``, ``isa_torque_n_m``,
        ``isa_electrical_power_w``, ``battery_power_w``, ``engine_mode`` (0 off, 1 fuelled,
        2 fuel cut), ``ratio``, ``effort`` (1 where the step's demand was feasible),
        ``demand_phase`` (what the cycle asks of the wheels: PHASE_STANDSTILL, PHASE_TRACTION,
        PHASE_COAST_BRAKE)
    summary : dict
        ``fuel_kg``, ``fuel_l``, ``fuel_economy_km_per_l``, ``distance_km``, ``soc_initial``,
        ``soc_final``, ``wall_time_s``, ``infeasible_steps`` ...
    vehicle, cycle : what it was computed for
    settings : OptimalSettings
    """

    data: dict[str, np.ndarray]
    summary: dict[str, float]
    vehicle: Any
    cycle: Any
    settings: OptimalSettings
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def time_s(self) -> np.ndarray:
        return self.data["time_s"]

    def summary_rows(self) -> list[tuple[str, str, str]]:
        """(label, value, unit) rows for printing."""
        s = self.summary
        rows = [
            ("architecture", s["architecture"], ""),
            ("distance", f"{s['distance_km']:.3f}", "km"),
        ]
        if "fuel_kg" in s:
            rows += [
                ("fuel, least possible", f"{1000 * s['fuel_kg']:.1f}", "g"),
                ("fuel economy, best possible", f"{s['fuel_economy_km_per_l']:.2f}", "km/L"),
                ("engine fuelled time", f"{s['engine_fuelled_time_s']:.0f}", "s"),
            ]
        if "gear_changes" in s:
            rows.append(("gear changes", f"{s['gear_changes']:.0f}", ""))
        if "engine_starts" in s:
            rows.append(
                (
                    "engine starts, each paid",
                    f"{s['engine_starts']:.0f} x {s['engine_start_energy_j']:.0f}",
                    "J",
                )
            )
        if "battery_terminal_kwh" in s:
            rows += [
                ("battery energy, terminal", f"{s['battery_terminal_kwh']:.3f}", "kWh"),
                ("energy, terminal, per km", f"{s['battery_terminal_wh_per_km']:.1f}", "Wh/km"),
            ]
        if "soc_initial" in s:
            rows.append(
                (
                    "SOC initial / final",
                    f"{100 * s['soc_initial']:.2f} / {100 * s['soc_final']:.2f}",
                    "%",
                )
            )
            rows.append(
                ("SOC min / max", f"{100 * s['soc_min']:.1f} / {100 * s['soc_max']:.1f}", "%")
            )
            if s.get("soc_step"):
                rows.append(("SOC grid step", f"{s['soc_step']:g}", "-"))
        rows.append(("time step", f"{s['dt_s']:g}", "s"))
        if s.get("infeasible_steps", 0):
            rows.append(("steps beyond the powertrain", f"{s['infeasible_steps']:.0f}", ""))
        rows.append(("wall time", f"{s['wall_time_s']:.2f}", "s"))
        return rows

    def to_dataframe(self):
        """The decisions per step as a pandas DataFrame (the last sample's decisions NaN)."""
        import pandas as pd

        n = len(self.data["time_s"])
        cols = {}
        for name, values in self.data.items():
            v = np.asarray(values, dtype=float)
            cols[name] = v if len(v) == n else np.append(v, np.nan)
        return pd.DataFrame(cols)

    def save(self, path: str | Path) -> Path:
        """Write the trace as CSV (``.csv``) or the whole result as ``.npz`` (arrays, and the
        summary as JSON)."""
        import json

        target = Path(path)
        suffix = target.suffix.lower()
        if suffix not in (".csv", ".npz"):
            raise ConfigurationError(f"{target}: the bound saves as .csv or .npz")
        # written beside the target and moved over it: a failure names the target and leaves
        # nothing half-written
        with atomic_output(target) as tmp:
            if suffix == ".csv":
                self.to_dataframe().to_csv(tmp, index=False)
            else:
                summary = json.dumps({k: v for k, v in self.summary.items()}, default=str)
                with open(tmp, "wb") as f:
                    np.savez_compressed(f, summary_json=np.array(summary), **self.data)
        return target


def _resampled(cycle: DriveCycle, dt_s: float):
    t = np.asarray(cycle.time_s, dtype=float)
    n = int(math.floor((t[-1] - t[0]) / dt_s + 1e-9))
    t_u = t[0] + dt_s * np.arange(n + 1)
    v = np.maximum(np.interp(t_u, t, cycle.speed_m_s), 0.0)
    grade = np.zeros_like(v) if cycle.grade_rad is None else np.interp(t_u, t, cycle.grade_rad)
    return t_u, v, grade


#: what the cycle asks of the wheels on a step (``OptimalResult["demand_phase"]``): the car at
#: rest, a driving force, or a braking one (the road load alone would slow the car too little)
PHASE_STANDSTILL, PHASE_TRACTION, PHASE_COAST_BRAKE = 0, 1, 2
PHASE_NAMES = {
    PHASE_STANDSTILL: "standstill",
    PHASE_TRACTION: "traction",
    PHASE_COAST_BRAKE: "coast and brake",
}
#: a step whose mean speed is below this counts as standstill [m/s]
STANDSTILL_SPEED_M_S = 0.05


def tractive_forces(p, v_mean, accel, sin_g, cos_g) -> np.ndarray:
    """The tractive force [N] each step needs: inertia at the equivalent mass plus the road
    load at the step's mean speed (negative: the step brakes)."""
    return np.array(
        [
            p[L.P_EQUIVALENT_MASS] * accel[k] + road_load_force(p, v_mean[k], sin_g[k], cos_g[k])
            for k in range(len(v_mean))
        ]
    )


def demand_phases(p, v_mean, accel, sin_g, cos_g) -> np.ndarray:
    """Each step's PHASE_*: standstill below STANDSTILL_SPEED_M_S, else the sign of the
    tractive force the step needs (:func:`tractive_forces`)."""
    force = tractive_forces(p, v_mean, accel, sin_g, cos_g)
    phase = np.where(force > 0.0, PHASE_TRACTION, PHASE_COAST_BRAKE)
    return np.where(v_mean < STANDSTILL_SPEED_M_S, PHASE_STANDSTILL, phase).astype(np.int64)


def _steps(cycle: DriveCycle, dt_s: float):
    """Step times, speeds at the step ends, and per step: mean speed, acceleration, grade."""
    t_u, v, grade = _resampled(cycle, dt_s)
    v_mean = 0.5 * (v[1:] + v[:-1])
    accel = np.diff(v) / dt_s
    g = 0.5 * (grade[1:] + grade[:-1])
    return t_u, v, np.ascontiguousarray(v_mean), np.ascontiguousarray(accel), np.sin(g), np.cos(g)


def optimal(
    vehicle: VehicleConfig | str | Path,
    cycle: DriveCycle | str | Path,
    *,
    final_soc: float | None = None,
    initial_soc: float | None = None,
    settings: OptimalSettings | None = None,
) -> OptimalResult:
    """The least fuel (or, for a BEV, battery energy) ``vehicle`` can use on ``cycle``.

    Parameters
    ----------
    vehicle : VehicleConfig, built-in name or TOML path
    cycle : DriveCycle, built-in name or CSV path
    final_soc : float, optional
        SOC the hybrid must end at [-]; default: its initial SOC (charge-sustaining)
    initial_soc : float, optional
        default: the vehicle file's
    settings : OptimalSettings, optional
        the grids

    Returns
    -------
    OptimalResult
    """
    started = time.perf_counter()
    settings = settings or OptimalSettings()
    the_vehicle = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    the_cycle = cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)
    arch = the_vehicle.architecture.name
    if arch not in SUPPORTED:
        raise ConfigurationError(
            f"hevsim optimal: architecture {arch!r} of {the_vehicle.name!r} has no bound yet; "
            f"supported: {', '.join(SUPPORTED)}"
        )
    if settings.paid_starts and arch not in PAID_STARTS:
        raise ConfigurationError(
            f"hevsim optimal: paid starts (--paid-starts, OptimalSettings.paid_starts) are "
            f"modelled for {', '.join(PAID_STARTS)} only, not for {arch!r} of "
            f"{the_vehicle.name!r}"
        )
    run = pack(the_vehicle, the_cycle, SimulationConfig())
    p, tab = run.p, run.tab
    t_u, v, v_mean, accel, sin_g, cos_g = _steps(the_cycle, settings.dt_s)
    dt = settings.dt_s
    distance_km = float(np.sum(v_mean) * dt / 1000.0)
    if arch == "bev":
        out = _bev_backward(
            the_vehicle, p, tab, t_u, v, v_mean, accel, sin_g, cos_g, dt, initial_soc
        )
    elif arch == "power_split":
        out = _split_bound(
            the_vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
        )
    elif arch == "p2_at":
        out = _p2_bound(
            the_vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
        )
    elif arch == "conventional_at":
        out = _at_bound(the_vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings)
    elif arch == "series":
        out = _series_bound(
            the_vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
        )
    else:
        out = _engine_bound(
            the_vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
        )
    data, summary = out
    data["demand_phase"] = demand_phases(p, v_mean, accel, sin_g, cos_g)
    summary.update(
        architecture=arch,
        vehicle=the_vehicle.name,
        cycle=the_cycle.name,
        distance_km=distance_km,
        dt_s=dt,
        wall_time_s=time.perf_counter() - started,
    )
    if "fuel_kg" in summary:
        density = run.engine_map.fuel_density_kg_l
        summary["fuel_l"] = summary["fuel_kg"] / density
        summary["fuel_economy_km_per_l"] = (
            distance_km / summary["fuel_l"] if summary["fuel_l"] > 0 else float("inf")
        )
    return OptimalResult(data, summary, the_vehicle, the_cycle, settings)


def _engine_bound(
    vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
):
    p, tab = run.p, run.tab
    engine_map = run.engine_map
    has_isa = vehicle.architecture.has_battery
    dt = settings.dt_s
    n_steps = len(v_mean)
    w_grid = np.linspace(
        engine_map.idle_speed_rad_s, engine_map.max_speed_rad_s, settings.n_engine_speed
    )
    if has_isa:
        isa = run.isa_map
        p_lo = -1.1 * isa.max_power_generating_w - 2000.0
        p_hi = 1.1 * isa.max_power_motoring_w + 2000.0
        # the grid passes through 0 W (the engine stopped, the ISA idle)
        n_neg = int(math.ceil(-p_lo / settings.power_step_w))
        n_p = n_neg + int(math.ceil(p_hi / settings.power_step_w)) + 1
        p0 = -n_neg * settings.power_step_w
    else:
        n_p = 1
        p0 = 0.0
    inv_dp = 1.0 / settings.power_step_w
    fuel = np.empty((n_steps, n_p))
    dec = np.zeros((n_steps, n_p, 4))
    effort = np.ones(n_steps)
    paid = has_isa and settings.paid_starts
    # with starts paid, the running engine's tables alone: the stopped engine is the
    # recursion's other state
    step_fuel_tables(p, tab, v_mean, accel, sin_g, cos_g, w_grid, settings.n_isa_torque,
                     1 if has_isa else 0, 0 if paid else 1, p0, inv_dp, fuel, dec,
                     effort)  # fmt: skip
    if paid:
        # the IVT output torque has the tractive force's sign
        braking = tractive_forces(p, v_mean, accel, sin_g, cos_g) <= 0.0
        effort[braking] = 1.0  # the stopped engine's brakes meet any braking demand
    w_best, t_isa_best, t_e_best = dec[..., 0], dec[..., 1], dec[..., 2]
    mode_best = dec[..., 3].astype(np.int64)

    k_fd = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    summary: dict[str, Any] = {"infeasible_steps": int(np.sum(effort < 1.0))}
    stopped = np.zeros(n_steps, dtype=bool)  # the engine stopped by the recursion's state
    if paid:
        soc, node, state, fuel_k, p_el, p_batt, soc_info = _p1_paid_starts_dp(
            vehicle, p, tab, fuel, p0, inv_dp, settings, initial_soc, final_soc, braking
        )
        stopped = state == 0
        summary.update(soc_info)
    elif not has_isa:
        node = np.zeros(n_steps, dtype=np.int64)
        fuel_k = fuel[:, 0]
        p_el = np.zeros(n_steps)
        p_batt = np.zeros(n_steps)
        soc = None
    else:
        soc, node, fuel_k, p_el, p_batt, soc_info = _soc_dp(
            vehicle, p, tab, fuel, p0, inv_dp, settings, initial_soc, final_soc
        )
        summary.update(soc_info)
    rows = np.arange(n_steps)
    w = np.where(stopped, 0.0, w_best[rows, node])
    mode = np.where(stopped, MODE_OFF, mode_best[rows, node])
    data = {
        "time_s": t_u,
        "vehicle_speed_m_s": v,
        "fuel_rate_kg_s": fuel_k,
        "engine_speed_rad_s": np.where(mode == MODE_OFF, 0.0, w),
        "engine_torque_n_m": np.where(mode == MODE_OFF, 0.0, t_e_best[rows, node]),
        "isa_torque_n_m": np.where(stopped, 0.0, t_isa_best[rows, node]),
        "isa_electrical_power_w": p_el,
        "battery_power_w": p_batt,
        "engine_mode": mode.astype(float),
        "ratio": np.where(w > 0, k_fd * v_mean / np.maximum(w, 1e-9), 0.0),
        "effort": effort,
    }
    if soc is not None:
        data["soc"] = soc
    summary["fuel_kg"] = float(np.sum(fuel_k) * dt)
    summary["engine_fuelled_time_s"] = float(np.sum(mode == MODE_FUELLED) * dt)
    return data, summary


def _soc_grid(vehicle, settings, initial_soc, final_soc):
    """(start SOC, end SOC, first node, nodes, nodes below the end SOC) of the recursion's
    grid, which passes through the final SOC exactly."""
    ds = settings.soc_step
    bt = vehicle.battery or vehicle.traction_battery
    soc_start = vehicle.initial_soc if initial_soc is None else float(initial_soc)
    soc_end = soc_start if final_soc is None else float(final_soc)
    lo = max(bt.soc_min, min(soc_start, soc_end) - settings.soc_window)
    hi = min(bt.soc_max, max(soc_start, soc_end) + settings.soc_window)
    if not lo <= soc_end <= hi:
        raise ConfigurationError(
            f"final_soc = {soc_end:g} is outside the battery's SOC window [{lo:g}, {hi:g}]"
        )
    n_below = int(math.floor((soc_end - lo) / ds + 1e-9))
    n_above = int(math.floor((hi - soc_end) / ds + 1e-9))
    return soc_start, soc_end, soc_end - n_below * ds, n_below + n_above + 1, n_below


def _soc_info(soc, ds, n_soc, dp_fuel_kg):
    """The summary's SOC figures of a recursion's trajectory."""
    return {
        "soc_initial": float(soc[0]),
        "soc_final": float(soc[-1]),
        "soc_min": float(soc.min()),
        "soc_max": float(soc.max()),
        "soc_step": ds,
        "soc_nodes": n_soc,
        "dp_fuel_kg": dp_fuel_kg,
    }


def _reachable(vehicle, cost_kg, soc_start, soc_end):
    """``cost_kg``, the recursion's least fuel from the start SOC, or a clear error where no
    control reaches the end SOC."""
    if not math.isfinite(cost_kg):
        raise ConfigurationError(
            f"no strategy of {vehicle.name!r} can end this cycle at SOC {soc_end:g} from "
            f"{soc_start:g} within the battery's limits"
        )
    return cost_kg


def start_energy_j(arch: str, p) -> float:
    """What a start costs the bound with paid starts [J]: the kinetic energy of the shaft the
    engine turns at its start speed, ``J w_start^2 / 2`` (``p1_ivt``: engine, flywheel, ISA and
    the IVT's input; ``series``: engine and generator; ``p2_at``: the engine alone, K0 open).
    The least a start from rest can cost: no friction, no machine or battery loss."""
    if arch == "p2_at":
        from ..components.k0_clutch_kernels import P_ENGINE_INERTIA

        inertia = p[P_ENGINE_INERTIA]
    else:
        inertia = p[L.P_INPUT_INERTIA]
    return 0.5 * inertia * p[L.P_ENGINE_START_SPEED] ** 2


def _starts_dp(vehicle, p, tab, fuel, fuel_off, p0, inv_dp, settings, initial_soc, final_soc):
    """The SOC recursion with the engine's state beside it (:attr:`OptimalSettings.paid_starts`):
    ``fuel`` the running engine's tables, ``fuel_off`` the stopped engine's (inf where it
    cannot stop), both over the battery's power less the accessory's; every start draws
    :func:`start_energy_j` from the battery. Returns (SOC, node, state: 0 stopped, 1 running,
    2 started; fuel rate, power less the accessory's with the starts' energy, battery power,
    summary)."""
    dt = settings.dt_s
    ds = settings.soc_step
    soc_start, soc_end, soc0, n_soc, n_below = _soc_grid(vehicle, settings, initial_soc, final_soc)
    e_start = start_energy_j(vehicle.architecture.name, p)
    n_steps, n_p = fuel.shape
    dp_w = 1.0 / inv_dp
    shift = int(round(e_start / (dt * dp_w)))
    p_acc = p[L.P_ACCESSORY_ELEC_POWER]
    dsoc_tab = np.empty((n_soc, n_p))
    soc_change_table(p, tab, soc0, ds, p0, dp_w, p_acc, dt, dsoc_tab)
    on = np.full((n_steps + 1, n_soc), np.inf)
    on[n_steps, n_below:] = 0.0  # charge-sustaining: end at or above the final SOC
    off = on.copy()
    start = on.copy()
    dp_backward_starts(fuel, fuel_off, dsoc_tab, shift, soc0, ds, dt, on, off, start)
    grid = soc0 + ds * np.arange(n_soc)
    start_cost = _reachable(
        vehicle,
        min(float(np.interp(soc_start, grid, on[0])), float(np.interp(soc_start, grid, off[0]))),
        soc_start,
        soc_end,
    )
    soc = np.empty(n_steps + 1)
    node = np.empty(n_steps, dtype=np.int64)
    state = np.empty(n_steps, dtype=np.int64)
    dp_forward_starts(p, tab, fuel, fuel_off, on, off, start, soc0, ds, p0, dp_w, p_acc,
                      e_start, dt, soc_start, soc, node, state)  # fmt: skip
    rows = np.arange(n_steps)
    fuel_k = np.where(state != 0, fuel[rows, node], fuel_off[rows, node])
    p_el = p0 + node * dp_w + np.where(state == 2, e_start / dt, 0.0)
    info = {
        **_soc_info(soc, ds, n_soc, start_cost),
        "engine_starts": int(np.sum(state == 2)),
        "engine_start_energy_j": e_start,
        "fuel_kg": float(np.sum(fuel_k) * dt),
        "regenerated_kwh": float(-np.sum(np.minimum(p_el, 0.0)) * dt / J_PER_KWH),
    }
    return soc, node, state, fuel_k, p_el, p_el + p_acc, info


def _p1_paid_starts_dp(
    vehicle, p, tab, fuel, p0, inv_dp, settings, initial_soc, final_soc, braking
):
    """The P1 recursion with the engine's state and every start paid from the battery
    (:attr:`OptimalSettings.paid_starts`) over the running engine's tables ``fuel``: the
    stopped engine is allowed on the steps where the wheels need ``braking`` (the brakes give
    it all), with no fuel and the ISA idle (the battery feeds the accessory alone). Returns
    what :func:`_starts_dp` does."""
    n_steps, n_p = fuel.shape
    fuel_off = np.full((n_steps, n_p), np.inf)
    fuel_off[braking, int(round(-p0 * inv_dp))] = 0.0
    return _starts_dp(vehicle, p, tab, fuel, fuel_off, p0, inv_dp, settings, initial_soc, final_soc)


def _soc_dp(vehicle, p, tab, fuel, p0, inv_dp, settings, initial_soc, final_soc):
    """The SOC-state recursion and the optimal trajectory read forwards from it."""
    dt = settings.dt_s
    ds = settings.soc_step
    soc_start, soc_end, soc0, n_soc, n_below = _soc_grid(vehicle, settings, initial_soc, final_soc)
    p_acc = p[L.P_ACCESSORY_ELEC_POWER]
    dp_w = 1.0 / inv_dp
    n_steps, n_p = fuel.shape
    dsoc_tab = np.empty((n_soc, n_p))
    soc_change_table(p, tab, soc0, ds, p0, dp_w, p_acc, dt, dsoc_tab)
    cost = np.full((n_steps + 1, n_soc), np.inf)
    cost[n_steps, n_below:] = 0.0  # charge-sustaining: end at or above the final SOC
    dp_backward(fuel, dsoc_tab, soc0, ds, dt, cost)
    soc = np.empty(n_steps + 1)
    node = np.empty(n_steps, dtype=np.int64)
    start_cost = _reachable(
        vehicle, float(np.interp(soc_start, soc0 + ds * np.arange(n_soc), cost[0])), soc_start,
        soc_end,
    )  # fmt: skip
    dp_forward(p, tab, fuel, cost, soc0, ds, p0, dp_w, p_acc, dt, soc_start, soc, node)
    rows = np.arange(n_steps)
    fuel_k = fuel[rows, node]
    p_el = p0 + node * dp_w
    p_batt = p_el + p_acc
    info = {
        **_soc_info(soc, ds, n_soc, start_cost),
        "regenerated_kwh": float(-np.sum(np.minimum(p_el, 0.0)) * dt / J_PER_KWH),
    }
    return soc, node, fuel_k, p_el, p_batt, info


#: the series bound's genset-power grid is no finer than this [W] (its range is the motor's
#: whole demand plus the genset's, some 170 kW: 100 W nodes would cost 5x the time for < 0.5 %)
SERIES_POWER_STEP_W = 500.0


def _series_bound(
    vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
):
    """The series hybrid: the motor's bus demand backwards, then the SOC recursion over the
    battery power, whose every node is a genset power (off where it is the demand, to the
    nearest node; the line's fuel where the genset delivers the difference)."""
    from ..architectures.series import motor_demand

    grade = np.arctan2(sin_g, cos_g)
    t_m, w_m, p_motor = motor_demand(vehicle, run, v_mean, accel, grade)
    line = run.maps["genset_line"]
    dp_w = max(settings.power_step_w, SERIES_POWER_STEP_W)
    lo = float(np.min(p_motor)) - line.max_power_w - dp_w
    hi = float(np.max(p_motor)) + dp_w
    n_lo = int(math.floor(lo / dp_w))
    p0 = n_lo * dp_w
    n_p = int(math.ceil(hi / dp_w)) - n_lo + 1
    p_node = p0 + dp_w * np.arange(n_p)
    p_gen = p_motor[:, None] - p_node[None, :]  # genset power of each node [W]
    on = (p_gen > 0.5 * dp_w) & (p_gen <= line.max_power_w)
    fuel = np.where(on, np.interp(p_gen, line.power_grid_w, line.fuel_rate_kg_s), np.inf)
    off = np.abs(p_gen) <= 0.5 * dp_w
    rows = np.arange(len(v_mean))
    if settings.paid_starts:
        # the running genset's nodes and the stopped genset's apart: a start is paid
        fuel_off = np.where(off, 0.0, np.inf)
        soc, node, state, fuel_k, p_el, p_batt, soc_info = _starts_dp(
            vehicle, run.p, run.tab, fuel, fuel_off, p0, 1.0 / dp_w, settings, initial_soc,
            final_soc,
        )  # fmt: skip
        gen_w = np.where(state == 0, 0.0, p_gen[rows, node])
    else:
        fuel[off] = 0.0
        soc, node, fuel_k, p_el, p_batt, soc_info = _soc_dp(
            vehicle, run.p, run.tab, fuel, p0, 1.0 / dp_w, settings, initial_soc, final_soc
        )
        gen_w = np.where(off[rows, node], 0.0, p_gen[rows, node])
    running = gen_w > 0.0
    dt = settings.dt_s
    data = {
        "time_s": t_u,
        "vehicle_speed_m_s": v,
        "soc": soc,
        "fuel_rate_kg_s": fuel_k,
        "engine_speed_rad_s": np.where(
            running, np.interp(gen_w, line.power_grid_w, line.speed_rad_s), 0.0
        ),
        "engine_torque_n_m": np.where(
            running, np.interp(gen_w, line.power_grid_w, line.engine_torque_n_m), 0.0
        ),
        "engine_mode": np.where(running, MODE_FUELLED, MODE_OFF).astype(float),
        "genset_electrical_power_w": gen_w,
        "isa_torque_n_m": t_m,
        "machine_speed_rad_s": w_m,
        "isa_electrical_power_w": p_motor,
        "battery_power_w": p_batt,
    }
    summary: dict[str, Any] = dict(soc_info)
    summary["fuel_kg"] = float(np.sum(fuel_k) * dt)
    summary["engine_fuelled_time_s"] = float(np.sum(running) * dt)
    summary["regenerated_kwh"] = float(-np.sum(np.minimum(p_motor, 0.0)) * dt / J_PER_KWH)
    summary["genset_starts"] = int(np.sum(np.diff(running.astype(int)) > 0) + int(running[0]))
    summary["infeasible_steps"] = int(np.sum(~np.any(np.isfinite(fuel) | off, axis=1)))
    return data, summary


#: the power-split bound's engine grid: carrier speeds across MG1's window, torques to full load
SPLIT_ENGINE_SPEEDS = 40
SPLIT_ENGINE_TORQUES = 31
#: the P2 bound's engine torques from zero to full load (per gear)
P2_ENGINE_TORQUES = 41


def _battery_power_range(p, tab, lo, hi):
    """The most the battery can discharge and charge [W] anywhere in the SOC window."""
    from ..components.battery_kernels import battery_power_limits

    limits = np.array(
        [battery_power_limits(p, tab, s, p[L.P_BATT_REF_TEMP_K]) for s in np.linspace(lo, hi, 21)]
    )
    return float(limits[:, 0].max()), float(limits[:, 1].max())


def _tabled_bound(vehicle, run, n_steps, n_decisions, fill, settings, initial_soc, final_soc):
    """The bound of an architecture whose per-step fuel tables run over the machines'
    electrical power: ``fill(p0, inv_dp, fuel, dec, effort, cand, modes)`` fills them (a grid
    through 0 W spanning what the battery can take and give with the accessory's share; modes
    1 the engine stopped, 2 turning, 3 both), then the SOC recursion, with the engine's state
    in it when its starts are paid. Returns the chosen decisions per step, the common trace and
    the summary."""
    p, tab = run.p, run.tab
    bt = vehicle.battery
    p_dis, p_chg = _battery_power_range(p, tab, bt.soc_min, bt.soc_max)
    p_acc = p[L.P_ACCESSORY_ELEC_POWER]
    dp_w = settings.power_step_w
    n_neg = int(math.ceil((p_chg + p_acc) / dp_w)) + 1
    n_p = n_neg + int(math.ceil(max(p_dis - p_acc, 0.0) / dp_w)) + 2
    p0 = -n_neg * dp_w
    fuel = np.empty((n_steps, n_p))
    dec = np.zeros((n_steps, n_p, n_decisions))
    effort = np.ones(n_steps)
    cand = np.zeros((2, n_decisions))
    rows = np.arange(n_steps)
    if settings.paid_starts:
        fill(p0, 1.0 / dp_w, fuel, dec, effort, cand, 2)
        fuel_off = np.empty((n_steps, n_p))
        dec_off = np.zeros((n_steps, n_p, n_decisions))
        fill(p0, 1.0 / dp_w, fuel_off, dec_off, np.ones(n_steps), cand, 1)
        soc, node, state, fuel_k, p_el, p_batt, soc_info = _starts_dp(
            vehicle, p, tab, fuel, fuel_off, p0, 1.0 / dp_w, settings, initial_soc, final_soc
        )
        chosen = np.where((state == 0)[:, None], dec_off[rows, node], dec[rows, node])
    else:
        fill(p0, 1.0 / dp_w, fuel, dec, effort, cand, 3)
        soc, node, fuel_k, p_el, p_batt, soc_info = _soc_dp(
            vehicle, p, tab, fuel, p0, 1.0 / dp_w, settings, initial_soc, final_soc
        )
        chosen = dec[rows, node]
    trace = {
        "soc": soc,
        "fuel_rate_kg_s": fuel_k,
        "isa_electrical_power_w": p_el,
        "battery_power_w": p_batt,
        "effort": effort,
    }
    summary: dict[str, Any] = dict(soc_info)
    summary["fuel_kg"] = float(np.sum(fuel_k) * settings.dt_s)
    summary["infeasible_steps"] = int(np.sum(effort < 1.0))
    return chosen, trace, summary


def _engine_trace(mode, speed, torque, dt, summary):
    """The engine's columns of a tabled bound's trace (zero where it is stopped)."""
    summary["engine_fuelled_time_s"] = float(np.sum(mode == MODE_FUELLED) * dt)
    return {
        "engine_speed_rad_s": np.where(mode == MODE_OFF, 0.0, speed),
        "engine_torque_n_m": np.where(mode == MODE_OFF, 0.0, torque),
        "engine_mode": mode.astype(float),
    }


def _p2_bound(vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc):
    """The P2 hybrid: per-step fuel tables over the machine's electrical power (gear, K0 open
    or closed, engine fuel-cut or fuelled on a torque grid; converter locked), then the SOC
    recursion."""
    from ..controllers import optimal_p2_kernels as K

    p, tab = run.p, run.tab

    def fill(p0, inv_dp, fuel, dec, effort, cand, modes):
        K.p2_step_fuel_tables(p, tab, v_mean, accel, sin_g, cos_g,
                              run.engine_map.max_speed_rad_s, run.isa_map.max_speed_rad_s,
                              P2_ENGINE_TORQUES, p0, inv_dp, fuel, dec, effort, cand,
                              modes)  # fmt: skip

    d, trace, summary = _tabled_bound(
        vehicle, run, len(v_mean), K.N_DECISIONS, fill, settings, initial_soc, final_soc
    )
    mode = d[:, K.D_MODE].astype(np.int64)
    gear = d[:, K.D_GEAR]
    w = d[:, K.D_SHAFT_SPEED]
    data = {"time_s": t_u, "vehicle_speed_m_s": v, **trace}
    data.update(_engine_trace(mode, w, d[:, K.D_ENGINE_TORQUE], settings.dt_s, summary))
    data.update(gear=gear, machine_speed_rad_s=w, isa_torque_n_m=d[:, K.D_MACHINE_TORQUE])
    summary["gear_changes"] = int(np.sum(np.diff(gear[gear > 0]) != 0))
    return data, summary


def _split_bound(
    vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings, initial_soc, final_soc
):
    """The power-split hybrid: per-step fuel tables over the machines' electrical power
    (engine stopped, fuel cut, or fuelled on a speed x torque grid), then the SOC recursion."""
    from ..components.planetary_kernels import P_LEVER_A, P_LEVER_B, P_MG2_RATIO
    from ..controllers import optimal_split_kernels as K

    p, tab = run.p, run.tab

    def fill(p0, inv_dp, fuel, dec, effort, cand, modes):  # modes: 3 (paid starts refused)
        K.split_step_fuel_tables(p, tab, v_mean, accel, sin_g, cos_g,
                                 run.engine_map.max_speed_rad_s, SPLIT_ENGINE_SPEEDS,
                                 SPLIT_ENGINE_TORQUES, p0, inv_dp, fuel, dec, effort,
                                 cand)  # fmt: skip

    d, trace, summary = _tabled_bound(
        vehicle, run, len(v_mean), K.N_DECISIONS, fill, settings, initial_soc, final_soc
    )
    mode = d[:, K.D_MODE].astype(np.int64)
    w_c = d[:, K.D_ENGINE_SPEED]
    w_r = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS] * v_mean
    data = {"time_s": t_u, "vehicle_speed_m_s": v, **trace}
    data.update(_engine_trace(mode, w_c, d[:, K.D_ENGINE_TORQUE], settings.dt_s, summary))
    data.update(
        mg1_speed_rad_s=p[P_LEVER_A] * w_c - p[P_LEVER_B] * w_r,
        mg1_torque_n_m=d[:, K.D_MG1_TORQUE],
        isa_torque_n_m=d[:, K.D_MG2_TORQUE],
        machine_speed_rad_s=p[P_MG2_RATIO] * w_r,
    )
    return data, summary


def _bev_backward(vehicle, p, tab, t_u, v, v_mean, accel, sin_g, cos_g, dt, initial_soc):
    """The battery-electric vehicle backwards: machine torque from the wheel demand (regeneration
    within the envelope, the battery's and the vehicle file's power limits), battery power from
    the machine's loss map, SOC from the internal-resistance model."""
    from ..controllers.optimal_kernels import bev_backward

    n = len(v_mean)
    soc0 = vehicle.initial_soc if initial_soc is None else float(initial_soc)
    soc = np.empty(n + 1)
    t_m = np.empty(n)
    p_el = np.empty(n)
    p_batt = np.empty(n)
    bev_backward(p, tab, v_mean, accel, sin_g, cos_g, soc0, dt, soc, t_m, p_el, p_batt)
    energy_j = float(np.sum(p_batt) * dt)
    distance_km = float(np.sum(v_mean) * dt / 1000.0)
    k_fd = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    data = {
        "time_s": t_u,
        "vehicle_speed_m_s": v,
        "soc": soc,
        "isa_torque_n_m": t_m,
        "engine_speed_rad_s": np.zeros(n),
        "machine_speed_rad_s": k_fd * v_mean,
        "isa_electrical_power_w": p_el,
        "battery_power_w": p_batt,
    }
    summary = {
        "battery_terminal_kwh": energy_j / J_PER_KWH,
        "battery_terminal_wh_per_km": energy_j / 3600.0 / distance_km if distance_km else 0.0,
        "soc_initial": float(soc[0]),
        "soc_final": float(soc[-1]),
        "soc_min": float(soc.min()),
        "soc_max": float(soc.max()),
        "soc_step": 0.0,
        "regenerated_kwh": float(-np.sum(np.minimum(p_el, 0.0)) * dt / J_PER_KWH),
    }
    return data, summary


def _at_bound(vehicle, run, t_u, v, v_mean, accel, sin_g, cos_g, settings):
    """The stepped gearbox without a battery: per step the least fuel in each gear (locked,
    or the converter or launch clutch slipping at an engine speed of the grid), then the gear
    sequence (each step's least when a shift costs nothing)."""
    from ..components.automatic_kernels import P_N_GEARS
    from ..controllers import optimal_at_kernels as K

    p = run.p
    n_steps = len(v_mean)
    n_gears = int(p[P_N_GEARS])
    fuel, dec, effort = _at_tables(run, v_mean, accel, sin_g, cos_g, settings)
    cost = np.empty((n_steps + 1, n_gears))
    choice = np.zeros((n_steps, n_gears), dtype=np.int64)
    K.gear_dp(fuel, settings.dt_s, settings.shift_cost_kg, cost, choice)
    gi = np.empty(n_steps, dtype=np.int64)
    prev = 0  # the car starts in first gear
    for k in range(n_steps):
        prev = gi[k] = choice[k, prev]
    rows = np.arange(n_steps)
    d = dec[rows, gi]
    fuel_k = fuel[rows, gi]
    gear = (gi + 1).astype(float)
    mode = d[:, K.D_MODE].astype(np.int64)
    w_e = d[:, K.D_ENGINE_SPEED]
    k_fd = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    ratios = np.asarray(vehicle.gearbox.gear_ratios, dtype=float)
    dt = settings.dt_s
    data = {
        "time_s": t_u,
        "vehicle_speed_m_s": v,
        "fuel_rate_kg_s": fuel_k,
        "gear": gear,
        "locked": d[:, K.D_LOCKED],
        "turbine_speed_rad_s": ratios[gi] * k_fd * v_mean,
        "effort": effort,
    }
    summary: dict[str, Any] = {}
    data.update(_engine_trace(mode, w_e, d[:, K.D_ENGINE_TORQUE], dt, summary))
    summary["fuel_kg"] = float(np.sum(fuel_k) * dt)
    summary["infeasible_steps"] = int(np.sum(effort < 1.0))
    moving = v_mean > 0.1
    summary["gear_changes"] = int(np.sum(np.diff(gear[moving]) != 0))
    summary["shift_cost_kg"] = settings.shift_cost_kg
    return data, summary


def _at_tables(run, v_mean, accel, sin_g, cos_g, settings):
    """The stepped gearbox's per-step least fuel rate in every gear, its decisions and the
    effort (see :func:`~hevsim.controllers.optimal_at_kernels.at_step_fuel_tables`)."""
    from ..components.automatic_kernels import P_N_GEARS
    from ..controllers import optimal_at_kernels as K

    p, tab = run.p, run.tab
    engine_map = run.engine_map
    n_steps = len(v_mean)
    n_gears = int(p[P_N_GEARS])
    w_grid = np.linspace(
        engine_map.idle_speed_rad_s, engine_map.max_speed_rad_s, settings.n_engine_speed
    )
    fuel = np.empty((n_steps, n_gears))
    dec = np.zeros((n_steps, n_gears, K.N_DECISIONS))
    effort = np.ones(n_steps)
    K.at_step_fuel_tables(p, tab, v_mean, accel, sin_g, cos_g, w_grid, fuel, dec, effort)
    return fuel, dec, effort


def gear_fuel_table(
    vehicle: VehicleConfig | str | Path,
    cycle: DriveCycle | str | Path,
    settings: OptimalSettings | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A stepped gearbox's least fuel rate [kg/s] at every step in every gear, as the
    ``conventional_at`` bound sees it: (step start times [s], table [n_steps, n_gears], inf
    where a gear cannot drive the step). Read along another gear sequence (a forward run's)
    it is the backward calculation of that sequence on the same maps."""
    settings = settings or OptimalSettings()
    the_vehicle = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    the_cycle = cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)
    if the_vehicle.architecture.name != "conventional_at":
        raise ConfigurationError(
            f"gear_fuel_table: {the_vehicle.name!r} is {the_vehicle.architecture.name!r}, "
            "not a conventional car with a stepped gearbox (conventional_at)"
        )
    run = pack(the_vehicle, the_cycle, SimulationConfig())
    t_u, _v, v_mean, accel, sin_g, cos_g = _steps(the_cycle, settings.dt_s)
    fuel, _dec, _effort = _at_tables(run, v_mean, accel, sin_g, cos_g, settings)
    return t_u[:-1], fuel
