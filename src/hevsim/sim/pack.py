"""Packing: a validated vehicle, a cycle and a run configuration become the kernel's arrays.

The vehicle's architecture packs its components (each component's packer fills its own slots
of the parameter array and its tables); this module adds what belongs to the run — the cycle,
the communication interval, the solver — and picks the architecture's compiled loop. Nothing
else crosses the boundary into the kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..architectures import Architecture
from ..architectures.base import pack_inverses
from ..components.battery_thermal import KELVIN, battery_thermal_of, pack_battery_thermal
from ..components.cabin import pack_cabin
from ..components.engine_thermal import start_engine_thermal
from ..core import layout as L
from ..core.ambient import air_density_ratio, full_load_factor, set_ambient
from ..core.loop import SOLVER_ADAPTIVE, SOLVER_HEUN, SOLVER_RK4
from ..cycles import DriveCycle
from ..errors import ConfigurationError
from ..vehicles import VehicleConfig
from .config import SimulationConfig

_UNUSED_TABLE = np.zeros(2)

#: ``p[P_SOLVER]`` of each solver
_SOLVER_CODES = {"adaptive": SOLVER_ADAPTIVE, "rk4": SOLVER_RK4, "heun": SOLVER_HEUN}


@dataclass(frozen=True)
class PackedRun:
    """Everything one kernel call needs, plus what the Python layer keeps for the result."""

    p: np.ndarray
    tab: np.ndarray
    x0: np.ndarray
    periods: np.ndarray
    n_steps: int
    log_every: int
    atol: np.ndarray
    architecture: Architecture
    kernels: SimpleNamespace
    maps: dict[str, Any] = field(default_factory=dict)

    # the maps the components built, by name (None where the architecture has none)
    @property
    def engine_map(self):
        return self.maps.get("engine_map")

    @property
    def ivt_map(self):
        return self.maps.get("ivt_map")

    @property
    def isa_map(self):
        return self.maps.get("isa_map")

    @property
    def battery_tables(self):
        return self.maps.get("battery_tables")

    @property
    def ecms_tables(self):
        return self.maps.get("ecms_tables")

    @property
    def tables(self):
        """The supervisor's tables (optimal line, wheel-torque envelope)."""
        return self.maps.get("tables")

    @property
    def dt_s(self) -> float:
        """Communication interval [s]."""
        return float(self.p[L.P_DT_COMM])

    @property
    def wheel_radius_m(self) -> float:
        """Rolling radius of the tyres [m]."""
        return float(self.p[L.P_WHEEL_RADIUS])

    @property
    def duration_s(self) -> float:
        """Duration of the run [s]."""
        return self.n_steps * self.dt_s


@dataclass
class RunArrays:
    """The arrays a kernel call writes: the log, the status counters, and the controllers'
    memory ``cs``, held supervisory requests ``r`` and held actuator commands ``u``."""

    log: np.ndarray
    status: np.ndarray
    cs: np.ndarray
    r: np.ndarray
    u: np.ndarray

    def copy(self) -> RunArrays:
        return RunArrays(
            *(a.copy(order="K") for a in (self.log, self.status, self.cs, self.r, self.u))
        )


def new_run_arrays(run: PackedRun, n_rows: int | None = None) -> RunArrays:
    """Fresh arrays for one run of ``run`` (``n_rows`` log rows; default: the whole log)."""
    rows = run.n_steps // run.log_every + 1 if n_rows is None else n_rows
    cs, r, u = initial_controller_arrays(run)
    return RunArrays(new_log(rows), np.zeros(L.N_STATUS), cs, r, u)


def new_log(rows: int) -> np.ndarray:
    """A log of ``rows`` x N_LOG, column-major: each channel is one contiguous column, so a
    result's channels are views of it, not copies (a 10 h run logged at 1 kHz is 8 GB once,
    not twice)."""
    return np.zeros((L.N_LOG, rows)).T


def run_compiled(run: PackedRun, arrays: RunArrays, x0=None, log_every=None):
    """The built-in compiled loop over the whole run; returns (final state, rows logged)."""
    return run.kernels.run_kernel(
        run.x0 if x0 is None else x0,
        run.p,
        run.tab,
        run.n_steps,
        run.periods,
        run.log_every if log_every is None else log_every,
        run.atol,
        arrays.log,
        arrays.status,
        arrays.cs,
        arrays.r,
        arrays.u,
    )


def _on_uniform_grid(x: np.ndarray, columns: dict, resample) -> tuple[np.ndarray, dict]:
    """``columns`` (name -> array on the points ``x``, or None) on a uniform grid: ``x``
    itself when its points are evenly spaced, else ``resample(x)``, linear between points."""
    steps = np.diff(x)
    if np.allclose(steps, steps[0], rtol=1e-9, atol=1e-9):
        x_u = x
        on_grid = {k: np.asarray(a, float) for k, a in columns.items() if a is not None}
    else:
        x_u = resample(x)
        on_grid = {k: np.interp(x_u, x, a) for k, a in columns.items() if a is not None}
    return x_u, {k: np.ascontiguousarray(a) for k, a in on_grid.items()}


def _time_grid(t: np.ndarray) -> np.ndarray:
    """0.1 s steps from the cycle's first point to its last."""
    dt = 0.1
    t_u = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    return t_u[t_u <= t[-1] + 1e-9]


def _uniform_cycle(cycle: DriveCycle) -> tuple[np.ndarray, np.ndarray, float, float, dict]:
    """The cycle's speed and grade on a uniform time grid (exact for a uniformly sampled
    cycle; otherwise resampled at 0.1 s, linear), and its ambient columns on the same grid
    (``{"temperature_c": ..., "pressure_kpa": ...}``, the ones it has), or on their own
    distance grid when the cycle keys them on distance (:func:`_uniform_distance_ambient`)."""
    by_distance = cycle.ambient_distance_m is not None
    columns = {"speed": cycle.speed_m_s, "grade": cycle.grade_rad}
    if not by_distance:
        columns["temperature_c"] = cycle.ambient_temperature_c
        columns["pressure_kpa"] = cycle.ambient_pressure_kpa
    t_u, on_grid = _on_uniform_grid(np.asarray(cycle.time_s, dtype=float), columns, _time_grid)
    speed = on_grid.pop("speed")
    grade = on_grid.pop("grade", None)
    if grade is None:
        grade = np.zeros_like(speed)
    ambient = _uniform_distance_ambient(cycle) if by_distance else on_grid
    return speed, grade, float(t_u[0]), float(1.0 / (t_u[1] - t_u[0])), ambient


#: the most points a distance-keyed ambient is resampled to (10 m steps over 1000 km)
MAX_AMBIENT_DISTANCE_POINTS = 100_001


def _distance_grid(d: np.ndarray) -> np.ndarray:
    """From 0 at the points' closest spacing, coarsened to at most
    :data:`MAX_AMBIENT_DISTANCE_POINTS`, to (or just past) the last point."""
    step_m = max(float(np.diff(d).min()), d[-1] / (MAX_AMBIENT_DISTANCE_POINTS - 1))
    n = int(math.ceil(d[-1] / step_m - 1e-9)) + 1
    return np.linspace(0.0, step_m * (n - 1), n)


def _uniform_distance_ambient(cycle: DriveCycle) -> dict:
    """A distance-keyed ambient on a uniform distance grid (as given when its points are evenly
    spaced, else :func:`_distance_grid`); ``"distance_m"`` holds the grid's first point and
    spacing."""
    given = {
        "temperature_c": cycle.ambient_temperature_c,
        "pressure_kpa": cycle.ambient_pressure_kpa,
    }
    d = np.asarray(cycle.ambient_distance_m, dtype=float)
    d_u, ambient = _on_uniform_grid(d, given, _distance_grid)
    ambient["distance_m"] = (float(d_u[0]), float(d_u[1] - d_u[0]))
    return ambient


def pack_ambient(
    packing, vehicle: VehicleConfig, config: SimulationConfig, cycle_ambient: dict
) -> bool:
    """The ambient's and the cabin's slots of ``p`` (and the cycle's ambient tables, when they
    vary): the start ambient, its density ratio and full-load factor, the climate loads'
    parameters. A cycle's ambient column overrides the run's constant; returns True when the
    ambient varies along the cycle (the loop then looks it up at each interval, on time or,
    when the cycle keys it so, on the distance driven)."""
    p = packing.p
    distance_grid = cycle_ambient.get("distance_m")
    temp_k = np.full(2, config.ambient.temperature_k)
    pressure_pa = np.full(2, config.ambient.pressure_pa)
    if "temperature_c" in cycle_ambient:
        temp_k = cycle_ambient["temperature_c"] + KELVIN
    if "pressure_kpa" in cycle_ambient:
        pressure_pa = cycle_ambient["pressure_kpa"] * 1e3
    varies = bool(np.ptp(temp_k) > 0.0 or np.ptp(pressure_pa) > 0.0)
    if varies:
        n = max(temp_k.size, pressure_pa.size)  # a constant of the run has two points
        packing.tables[L.T_CYCLE_AMBIENT_TEMP] = (
            temp_k if temp_k.size == n else np.full(n, temp_k[0])
        )
        packing.tables[L.T_CYCLE_AMBIENT_PRESSURE] = (
            pressure_pa if pressure_pa.size == n else np.full(n, pressure_pa[0])
        )
    p[L.P_AMBIENT_VARIES] = 0.0
    if varies:
        p[L.P_AMBIENT_VARIES] = 1.0 if distance_grid is None else 2.0
        if distance_grid is None:  # on the cycle's own time grid
            p[L.P_AMBIENT_X0] = p[L.P_CYCLE_T0]
            p[L.P_AMBIENT_INV_DX] = p[L.P_CYCLE_INV_DT]
        else:
            p[L.P_AMBIENT_X0] = distance_grid[0]
            p[L.P_AMBIENT_INV_DX] = 1.0 / distance_grid[1]
    p[L.P_AMBIENT_TEMP_K] = float(temp_k[0])
    p[L.P_AMBIENT_PRESSURE_PA] = float(pressure_pa[0])
    p[L.P_AIR_DENSITY_RATIO] = air_density_ratio(p[L.P_AMBIENT_TEMP_K], p[L.P_AMBIENT_PRESSURE_PA])
    p[L.P_FULL_LOAD_FACTOR] = full_load_factor(p, p[L.P_AMBIENT_TEMP_K], p[L.P_AMBIENT_PRESSURE_PA])
    architecture = vehicle.architecture
    electric = vehicle.accessory.kind == "electrical" or not architecture.has_engine
    pack_cabin(vehicle.cabin, p, architecture.has_engine, electric)
    return varies


def pack_battery_temperature(
    packing, vehicle: VehicleConfig, config: SimulationConfig
) -> float | None:
    """The battery's thermal slots and table; returns the cells' start temperature [K] (None
    without a battery). A warm start holds them at the tables' reference temperature."""
    if not vehicle.architecture.has_battery:
        return None
    thermal, mass_kg, field = battery_thermal_of(vehicle)
    dynamic = config.initial_temperature_c is not None
    if dynamic and mass_kg <= 0.0:
        raise ConfigurationError(
            f"vehicle {vehicle.name!r}: {field} = {mass_kg:g}: a cold start "
            "(initial_temperature_c) needs the pack's mass for its heat capacity; give it"
        )
    ref_k = pack_battery_thermal(
        thermal, mass_kg if mass_kg > 0.0 else 1.0, packing.p, packing.tables, dynamic
    )
    return packing.p[L.P_INITIAL_TEMP_K] if dynamic else ref_k


def controller_periods(vehicle: VehicleConfig, dt: float, fidelity: str = "full") -> np.ndarray:
    """Controller periods as whole numbers of communication intervals; refuses any other.

    With ``fidelity="fast"`` a period shorter than the interval (the 1 ms driver and local
    units against the fast fidelity's 4 ms interval) runs once per interval instead; every
    longer period must still be a whole multiple of it.
    """
    rates = vehicle.rates
    out = []
    for name in ("driver_period_s", "local_period_s", "tcu_period_s", "scu_period_s"):
        period = getattr(rates, name)
        if fidelity == "fast" and period < dt * (1.0 - 1e-9):
            out.append(1)
            continue
        n = round(period / dt)
        if n < 1 or abs(n * dt - period) > 1e-9 * max(1.0, period):
            raise ConfigurationError(
                f"rates.{name} = {period:g} s is not a whole multiple of the communication "
                f"interval {dt:g} s (paper §4.2: controllers run at multiples of the base tick)"
            )
        out.append(n)
    return np.array(out, dtype=np.int64)


def pack(vehicle: VehicleConfig, cycle: DriveCycle, config: SimulationConfig) -> PackedRun:
    """Turn a vehicle, a cycle and a configuration into the kernel's arrays."""
    dt = config.communication_interval_s
    periods = controller_periods(vehicle, dt, config.fidelity)
    architecture = vehicle.architecture
    if config.fidelity == "fast" and architecture.fast_fidelity_refused:
        raise ConfigurationError(
            f"vehicle {vehicle.name!r}: architecture {architecture.name!r} does not run with "
            f'fidelity="fast": {architecture.fast_fidelity_refused}; use fidelity="full"'
        )
    packing = architecture.pack(vehicle)
    p = packing.p
    speed, grade, t0, inv_dt, cycle_ambient = _uniform_cycle(cycle)
    p[L.P_CYCLE_T0] = t0
    p[L.P_CYCLE_INV_DT] = inv_dt
    packing.tables[L.T_CYCLE_SPEED] = speed
    packing.tables[L.T_CYCLE_GRADE] = grade
    tol_km_h = config.trace_tolerance_km_h or cycle_tolerance_km_h(cycle.name)
    p[L.P_TRACE_TOLERANCE] = tol_km_h / 3.6
    if config.initial_temperature_c is not None:
        p[L.P_INITIAL_TEMP_K] = config.initial_temperature_c + KELVIN
    pack_ambient(packing, vehicle, config, cycle_ambient)
    battery_start_k = pack_battery_temperature(packing, vehicle, config)
    p[L.P_DT_COMM] = dt
    p[L.P_SOLVER] = float(_SOLVER_CODES[config.solver])
    p[L.P_RTOL] = config.rtol
    p[L.P_MAX_SUBSTEPS] = {"adaptive": config.max_substeps, "rk4": config.rk4_substeps}.get(
        config.solver, 1
    )
    pack_inverses(p)
    tab = flatten_tables(packing.tables, p)

    duration = float(cycle.time_s[-1] - cycle.time_s[0])
    n_steps = int(round(duration / dt))
    if config.log_interval_s is None:
        log_every = 1
    else:
        log_every = max(1, int(round(config.log_interval_s / dt)))
    initial_soc = None
    if architecture.has_battery:
        initial_soc = config.initial_soc if config.initial_soc is not None else vehicle.initial_soc
    architecture.initial_state(vehicle, float(cycle.speed_m_s[0]), initial_soc, packing)
    if architecture.has_engine:
        start_engine_thermal(vehicle.engine_thermal, p, packing.x0)
    if battery_start_k is not None:
        packing.x0[L.X_BATTERY_TEMP_K] = battery_start_k
    return PackedRun(
        p=p,
        tab=tab,
        x0=packing.x0,
        periods=periods,
        n_steps=n_steps,
        log_every=log_every,
        atol=packing.atol,
        architecture=architecture,
        kernels=architecture.kernels(vehicle),
        maps=packing.maps,
    )


def flatten_tables(tables_by_slot: dict[int, np.ndarray], p: np.ndarray) -> np.ndarray:
    """Concatenate the tables into one array, writing each one's offset and shape into ``p``."""
    parts = []
    offset = 0
    for slot in range(L.N_TABLES):
        # a table the architecture does not use is a two-point placeholder
        table = np.ascontiguousarray(tables_by_slot.get(slot, _UNUSED_TABLE), dtype=np.float64)
        if table.ndim not in (1, 2) or table.shape[0] < 2:
            raise ConfigurationError(f"table {slot}: needs 1 or 2 dimensions of >= 2 points")
        if not np.all(np.isfinite(table)):
            raise ConfigurationError(f"table {slot}: contains NaN or inf")
        base = L.P_TABLES + 3 * slot
        p[base] = offset
        p[base + 1] = table.shape[0]
        p[base + 2] = table.shape[1] if table.ndim == 2 else 1
        parts.append(table.ravel())
        offset += table.size
    return np.concatenate(parts)


def cycle_tolerance_km_h(name: str) -> float:
    """Speed tolerance of a cycle's test procedure [km/h] (paper Table 7: EPA 2 mph = 3.2 km/h
    for FTP-75 and HWFET, and the other EPA schedules: UDDS, US06, SC03, LA92; EC 2 km/h for
    NEDC; 10-15 and others take 2 km/h)."""
    key = name.lower().replace("-", "").replace("_", "")
    if key in ("ftp75", "hwfet", "udds", "us06", "sc03", "la92"):
        return 3.2
    return 2.0


def initial_controller_arrays(run: PackedRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controller memory ``cs``, held supervisory requests ``r`` and held actuator commands
    ``u`` at the start of a run: engine running and fuelled at its initial speed, clutch
    locked and engaged."""
    cs = np.zeros(L.N_CONTROLLER_STATES)
    cs[L.C_FUEL_ON] = 1.0
    cs[L.C_ENGINE_RUNNING] = 1.0
    cs[L.C_ECMS_S] = run.p[L.P_ECMS_S0]
    cs[L.C_TARGET_SPEED] = run.x0[L.X_INPUT_SPEED]
    cs[L.C_MCU_SHAFT_MOTOR] = -1.0  # the MCU has not evaluated its limits yet
    r = np.zeros(L.N_REQUESTS)
    u = np.zeros(L.N_INPUTS)
    u[L.U_CLUTCH_LOCKED] = 1.0
    u[L.U_CLUTCH] = 1.0
    u[L.U_FUEL_ON] = 1.0
    u[L.U_SLIP_SIGN] = 1.0
    u[L.U_GRADE_COS] = 1.0
    set_ambient(u, run.p, run.p[L.P_AMBIENT_TEMP_K], run.p[L.P_AMBIENT_PRESSURE_PA])
    gear = run.maps.get("initial_gear")
    if gear is not None:  # a stepped gearbox starts in the gear its packer chose
        u[L.U_GEAR] = u[L.U_GEAR_NEXT] = r[L.R_GEAR] = cs[L.C_ARCH] = gear
    return cs, r, u
