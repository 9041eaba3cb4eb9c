"""Tables the supervisory controller reads, built once before a run (DESIGN.md §1: expensive
optimisation belongs in tables, not in the 8 ms loop).

* ``max_wheel_torque_n_m(v)``: the most wheel torque the engine can give through the IVT at
  vehicle speed ``v``; the accelerator pedal asks for a fraction of it.
* ``optimal_speed_rad_s(P_wheel, v)``: the tank-to-wheel optimal operating line — the engine
  speed that delivers wheel power ``P_wheel`` at ``v`` with least fuel, the IVT loss at each
  candidate ratio, the final-drive loss and the accessory load included, the ratio within its
  range at that speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..components.engine import EngineMap
from ..components.grids import grid_descriptor
from ..components.ivt import IvtLossMap
from ..core import layout as L


def uniform_interp2(table, x_grid, y_grid, x, y):
    """Bilinear interpolation of ``table[ix, iy]`` on uniform grids, clamped (numpy)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    sx = np.clip((x - x_grid[0]) / (x_grid[1] - x_grid[0]), 0.0, len(x_grid) - 1.000000001)
    sy = np.clip((y - y_grid[0]) / (y_grid[1] - y_grid[0]), 0.0, len(y_grid) - 1.000000001)
    i = sx.astype(int)
    j = sy.astype(int)
    fx = sx - i
    fy = sy - j
    a = table[i, j] + fy * (table[i, j + 1] - table[i, j])
    b = table[i + 1, j] + fy * (table[i + 1, j + 1] - table[i + 1, j])
    return a + fx * (b - a)


@dataclass(frozen=True)
class SupervisorTables:
    """Tables of the baseline supervisory strategy on uniform grids."""

    speed_grid_m_s: np.ndarray
    wheel_power_grid_w: np.ndarray
    max_wheel_torque_n_m: np.ndarray  # [speed]
    optimal_speed_rad_s: np.ndarray  # [wheel power, speed]
    optimal_fuel_kg_s: np.ndarray  # [wheel power, speed], NaN where infeasible


def ivt_input_torque_grid(
    ivt: IvtLossMap,
    p_grid,
    v_grid,
    w_cand,
    k,
    wheel_radius_m,
    final_drive_ratio,
    final_drive_efficiency,
    ratio_max,
):
    """IVT input torque [N m] that delivers wheel power ``p_grid`` at vehicle speed ``v_grid``
    with the engine at ``w_cand`` (eq. 2 with the loss of eqs. 3-4), on a [power, speed, engine
    speed] grid, and where that is feasible (ratio in range, output torque within T_max).
    Below 1 m/s the tables are read at 1 m/s."""
    v3 = np.maximum(v_grid, 1.0)[None, :, None]
    w3 = w_cand[None, None, :]
    ratio3 = k * v3 / w3
    t_out3 = (
        p_grid[:, None, None] * wheel_radius_m / v3 / (final_drive_ratio * final_drive_efficiency)
    )
    tn3 = t_out3 / np.interp(ratio3, ivt.ratio_grid, ivt.max_output_torque_n_m)
    loss3 = uniform_interp2(
        ivt.loss_torque_n_m,
        ivt.ratio_grid,
        ivt.normalised_torque_grid,
        np.broadcast_to(ratio3, tn3.shape),
        np.clip(tn3, 0.0, 1.0),
    )
    return ratio3 * t_out3 + loss3, (ratio3 <= ratio_max) & (tn3 <= 1.0)


def output_torque_at_input_torque(ivt: IvtLossMap, ratio, input_torque_n_m, iterations=4):
    """IVT output torque [N m] that an input torque gives at ``ratio`` (eq. 2 solved for T_out
    with the loss of eq. 3 by fixed-point iteration), capped at T_max(R) of eq. (4)."""
    ratio = np.asarray(ratio, dtype=float)
    t_max = np.interp(ratio, ivt.ratio_grid, ivt.max_output_torque_n_m)
    t_out = np.zeros(np.broadcast(ratio, input_torque_n_m).shape)
    for _ in range(iterations):
        loss = uniform_interp2(
            ivt.loss_torque_n_m,
            ivt.ratio_grid,
            ivt.normalised_torque_grid,
            ratio,
            np.clip(np.abs(t_out) / t_max, 0.0, 1.0),
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            t_out = np.where(ratio > 1e-9, (input_torque_n_m - loss) / ratio, t_max)
        t_out = np.minimum(t_out, t_max)
    return t_out


def build_supervisor_tables(
    engine: EngineMap,
    ivt: IvtLossMap,
    *,
    wheel_radius_m: float,
    final_drive_ratio: float,
    final_drive_efficiency: float,
    ratio_max: float,
    accessory_mech_power_w: float,
    max_speed_m_s: float = 55.0,
    n_speed: int = 111,
    n_power: int = 81,
    n_engine_speed: int = 160,
) -> SupervisorTables:
    """Build the pedal map and the tank-to-wheel optimal operating line (numpy, vectorised)."""
    v_grid = np.linspace(0.0, max_speed_m_s, n_speed)
    w_cand = np.linspace(engine.idle_speed_rad_s, engine.max_speed_rad_s, n_engine_speed)
    k = final_drive_ratio / wheel_radius_m
    full = np.interp(w_cand, engine.speed_grid_rad_s, engine.full_load_torque_n_m)
    t_acc = accessory_mech_power_w / w_cand

    # --- pedal map: most wheel torque over all engine speeds at each vehicle speed
    vv, ww = np.meshgrid(v_grid, w_cand, indexing="ij")
    ratio = k * vv / ww
    feasible = ratio <= ratio_max
    t_out = output_torque_at_input_torque(ivt, ratio, (full - t_acc)[None, :])
    t_wheel = np.where(feasible, t_out * final_drive_ratio * final_drive_efficiency, -np.inf)
    max_wheel = t_wheel.max(axis=1)
    max_wheel = np.maximum(max_wheel, 0.0)

    # --- optimal operating line
    p_wheel_max = float(np.max(max_wheel * v_grid / wheel_radius_m))
    p_grid = np.linspace(0.0, p_wheel_max, n_power)
    w3 = w_cand[None, None, :]
    t_in3, feasible3 = ivt_input_torque_grid(
        ivt,
        p_grid,
        v_grid,
        w_cand,
        k,
        wheel_radius_m,
        final_drive_ratio,
        final_drive_efficiency,
        ratio_max,
    )
    t_in3 = t_in3 + accessory_mech_power_w / w3
    ok = feasible3 & (t_in3 <= full[None, None, :])
    fuel3 = uniform_interp2(
        engine.fuel_rate_kg_s,
        engine.speed_grid_rad_s,
        engine.torque_grid_n_m,
        np.broadcast_to(w3, t_in3.shape),
        np.clip(t_in3, 0.0, None),
    )
    fuel3 = np.where(ok, fuel3, np.inf)
    best = np.argmin(fuel3, axis=2)
    best_fuel = np.take_along_axis(fuel3, best[..., None], axis=2)[..., 0]
    w_best = w_cand[best]
    # where nothing is feasible (beyond the engine), run at the speed of maximum power
    p_engine = full * w_cand
    w_max_power = w_cand[np.argmax(p_engine)]
    w_best = np.where(np.isfinite(best_fuel), w_best, w_max_power)
    best_fuel = np.where(np.isfinite(best_fuel), best_fuel, np.nan)
    return SupervisorTables(
        speed_grid_m_s=v_grid,
        wheel_power_grid_w=p_grid,
        max_wheel_torque_n_m=max_wheel,
        optimal_speed_rad_s=w_best,
        optimal_fuel_kg_s=best_fuel,
    )


@dataclass(frozen=True)
class EcmsTables:
    """Equivalent-consumption-minimisation tables of the hybrid's supervisory strategy.

    For wheel power ``P`` at vehicle speed ``v`` and equivalence factor ``s``, the engine speed,
    the ISA torque and whether to cut fuel (the ISA then drives and drags the engine) that
    minimise ``m_fuel + s * P_elec / LHV``; arrays are ``[s, power, speed]``.
    """

    s_grid: np.ndarray
    wheel_power_grid_w: np.ndarray
    speed_grid_m_s: np.ndarray
    engine_speed_rad_s: np.ndarray
    isa_torque_n_m: np.ndarray
    fuel_cut: np.ndarray  # 1 where the ISA alone drives (engine dragged, fuel cut)
    equivalent_fuel_kg_s: np.ndarray


class BatteryPrice(NamedTuple):
    """What the ECMS needs to price the battery's chemical power: the internal-resistance model
    at one SOC (a key of the tables' cache: a pack's capacity does not enter it)."""

    ocv_v: float
    r_discharge_ohm: float
    r_charge_ohm: float
    coulombic_efficiency: float

    @classmethod
    def at(cls, battery, soc: float) -> BatteryPrice:
        """From :class:`~hevsim.components.battery.BatteryTables` at ``soc``."""
        return cls(
            float(np.interp(soc, battery.soc_grid, battery.ocv_v)),
            float(np.interp(soc, battery.soc_grid, battery.r_discharge_ohm)),
            float(np.interp(soc, battery.soc_grid, battery.r_charge_ohm)),
            float(battery.coulombic_efficiency),
        )


def chemical_power_w(price: BatteryPrice, terminal_w: np.ndarray) -> np.ndarray:
    """The battery's chemical power [W] (OCV times the charge rate, with the coulombic
    efficiency on charge) at terminal power ``terminal_w`` [W] (negative charging), from the
    internal-resistance model ``price``; ``inf`` beyond the power the pack can deliver."""
    ocv = price.ocv_v
    r = np.where(terminal_w >= 0.0, price.r_discharge_ohm, price.r_charge_ohm)
    disc = ocv * ocv - 4.0 * r * terminal_w
    current_a = (ocv - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * r)
    chem = ocv * current_a * np.where(current_a < 0.0, price.coulombic_efficiency, 1.0)
    return np.where(disc >= 0.0, chem, np.inf)


def build_ecms_tables(
    engine: EngineMap,
    ivt: IvtLossMap,
    isa,
    *,
    wheel_radius_m: float,
    final_drive_ratio: float,
    final_drive_efficiency: float,
    ratio_max: float,
    s_grid: np.ndarray | None = None,
    max_speed_m_s: float = 55.0,
    n_speed: int = 56,
    n_power: int = 41,
    n_engine_speed: int = 40,
    n_isa_torque: int = 29,
    battery_price: BatteryPrice | None = None,
    bus_power_w: float = 0.0,
) -> EcmsTables:
    """Tabulate the ECMS optimum over wheel power, vehicle speed and equivalence factor.

    The candidates are engine speeds from idle to maximum (the ratio within its range at that
    vehicle speed) and ISA torques across its envelope; the engine supplies the rest of the IVT
    input torque (eq. 2 with the loss of eq. 3) within its full load, or, as one more
    candidate, is dragged with fuel cut while the ISA supplies all of it and the motoring
    torque. Battery power limits are not known here; the controller applies them at run time.

    With ``battery_price`` the equivalence factor prices the battery's chemical power, what the
    SOC integrates, instead of the machine's electrical power: the pack's internal resistance
    on both ways and its coulombic efficiency on charge, at the terminal power the machine adds
    to ``bus_power_w`` (the electrical accessory's draw). A charge stored and given back then
    costs its round trip, so the strategy no longer charges at one operating point to assist at
    another for less than the round trip loses (issue 13 item 3).
    """
    if s_grid is None:
        s_grid = np.linspace(1.0, 5.0, 9)
    lhv = engine.fuel_lhv_j_kg
    v_grid = np.linspace(0.0, max_speed_m_s, n_speed)
    k = final_drive_ratio / wheel_radius_m
    w_cand = np.linspace(engine.idle_speed_rad_s, engine.max_speed_rad_s, n_engine_speed)
    full = np.interp(w_cand, engine.speed_grid_rad_s, engine.full_load_torque_n_m)
    motoring = np.interp(w_cand, engine.speed_grid_rad_s, engine.motoring_torque_n_m)
    t_mot_max = np.interp(w_cand, isa.speed_grid_rad_s, isa.max_torque_motoring_n_m)
    t_gen_max = np.interp(w_cand, isa.speed_grid_rad_s, isa.max_torque_generating_n_m)
    t_isa_frac = np.linspace(-1.0, 1.0, n_isa_torque)

    # wheel power grid: up to what the engine and the ISA can give together
    p_max = float(np.max(full * w_cand) + isa.max_power_motoring_w) * 0.95
    p_grid = np.linspace(0.0, p_max, n_power)
    w3 = w_cand[None, None, :]
    t_in3, feasible3 = ivt_input_torque_grid(
        ivt,
        p_grid,
        v_grid,
        w_cand,
        k,
        wheel_radius_m,
        final_drive_ratio,
        final_drive_efficiency,
        ratio_max,
    )

    # ISA candidates [P, v, w, j]: torque from -generating to +motoring limit at that speed
    t_isa4 = np.where(
        t_isa_frac[None, None, None, :] >= 0.0,
        t_isa_frac[None, None, None, :] * t_mot_max[None, None, :, None],
        t_isa_frac[None, None, None, :] * t_gen_max[None, None, :, None],
    )
    t_e4 = t_in3[..., None] - t_isa4
    ok4 = feasible3[..., None] & (t_e4 >= 0.0) & (t_e4 <= full[None, None, :, None])
    fuel4 = uniform_interp2(
        engine.fuel_rate_kg_s,
        engine.speed_grid_rad_s,
        engine.torque_grid_n_m,
        np.broadcast_to(w3[..., None], t_e4.shape),
        np.clip(t_e4, 0.0, None),
    )
    p_el4 = t_isa4 * w3[..., None] + uniform_interp2(
        isa.loss_power_w,
        isa.speed_grid_rad_s,
        isa.torque_grid_n_m,
        np.broadcast_to(w3[..., None], t_isa4.shape),
        t_isa4,
    )
    # the fuel-cut candidate: ISA supplies the input torque and drags the engine
    t_isa_fc = t_in3 - motoring[None, None, :]
    ok_fc = feasible3 & (t_isa_fc <= t_mot_max[None, None, :])
    p_el_fc = t_isa_fc * w3 + uniform_interp2(
        isa.loss_power_w,
        isa.speed_grid_rad_s,
        isa.torque_grid_n_m,
        np.broadcast_to(w3, t_isa_fc.shape),
        np.clip(t_isa_fc, None, isa.torque_grid_n_m[-1]),
    )

    if battery_price is not None:
        p_el4 = chemical_power_w(battery_price, p_el4 + bus_power_w)
        p_el_fc = chemical_power_w(battery_price, p_el_fc + bus_power_w)

    n_s = len(s_grid)
    shape = (n_s, n_power, n_speed)
    w_best = np.empty(shape)
    t_best = np.empty(shape)
    fc_best = np.zeros(shape)
    cost_best = np.empty(shape)
    w_max_power = w_cand[np.argmax(full * w_cand)]
    for i, s in enumerate(s_grid):
        cost4 = np.where(ok4, fuel4 + s * p_el4 / lhv, np.inf)
        j_best = np.argmin(cost4, axis=3)
        c_hyb = np.take_along_axis(cost4, j_best[..., None], axis=3)[..., 0]
        t_hyb = np.take_along_axis(t_isa4 * np.ones_like(cost4), j_best[..., None], axis=3)[..., 0]
        c_fc = np.where(ok_fc, s * p_el_fc / lhv, np.inf)
        use_fc = c_fc < c_hyb
        cost3 = np.where(use_fc, c_fc, c_hyb)
        t3 = np.where(use_fc, t_isa_fc, t_hyb)
        w_i = np.argmin(cost3, axis=2)
        cost = np.take_along_axis(cost3, w_i[..., None], axis=2)[..., 0]
        finite = np.isfinite(cost)
        w_best[i] = np.where(finite, w_cand[w_i], w_max_power)
        t_best[i] = np.where(
            finite, np.take_along_axis(t3, w_i[..., None], axis=2)[..., 0], isa.max_torque_n_m
        )
        fc_best[i] = np.where(
            finite, np.take_along_axis(use_fc, w_i[..., None], axis=2)[..., 0], 0.0
        )
        cost_best[i] = np.where(finite, cost, np.nan)
    return EcmsTables(
        s_grid=np.asarray(s_grid, dtype=float),
        wheel_power_grid_w=p_grid,
        speed_grid_m_s=v_grid,
        engine_speed_rad_s=w_best,
        isa_torque_n_m=t_best,
        fuel_cut=fc_best,
        equivalent_fuel_kg_s=cost_best,
    )


def pack_ecms_tables(p, tables: dict, s_grid, wheel_power_grid_w, speed_grid_m_s, by_slot) -> None:
    """An ECMS strategy's grids into ``p`` and its ``[s, power, speed]`` tables, stacked as
    ``[s x power, speed]`` for the kernel's ``lookup_sliced``, into their ``by_slot`` slots."""
    p[L.P_ECMS_P0], p[L.P_ECMS_INV_DP] = grid_descriptor(wheel_power_grid_w, "ECMS power")
    p[L.P_ECMS_V0], p[L.P_ECMS_INV_DV] = grid_descriptor(speed_grid_m_s, "ECMS speed")
    p[L.P_ECMS_SG0], p[L.P_ECMS_INV_DS] = grid_descriptor(s_grid, "ECMS factor")
    p[L.P_ECMS_NP] = len(wheel_power_grid_w)
    p[L.P_ECMS_S_MIN] = float(s_grid[0])
    p[L.P_ECMS_S_MAX] = float(s_grid[-1])
    rows = len(s_grid) * len(wheel_power_grid_w)
    for slot, table in by_slot.items():
        tables[slot] = table.reshape(rows, -1)
