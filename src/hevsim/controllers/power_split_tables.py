"""Tables of the power-split's supervisory strategy, built once before a run (issue 14).

* ``line_speed_rad_s(P_e)``: the engine's best-efficiency line, the speed at which the
  engine gives power ``P_e`` with least fuel (monotone in power, so the speed target never
  jumps back as the demand grows).
* ``engine_power_w(s, P_wheel, v)``: the equivalent-consumption choice (ECMS) of engine power
  for wheel power ``P_wheel`` at vehicle speed ``v`` and equivalence factor ``s``, 0 for
  electric drive. Each candidate puts the engine on the line (its speed clipped to what MG1's
  speed limit allows at that vehicle speed), MG1 reacting the carrier torque through the
  lever, MG2 giving the rest of the ring torque; the cost is
  ``m_fuel + s (P_mg1 + P_mg2 + P_accessory) / LHV`` with both machines' losses from their
  maps. Candidates beyond an envelope (engine full load, MG1 and MG2 torque, MG1 speed, the
  battery's power at the SOC target) are refused; above the electric-drive speed limit the
  engine cannot be off.
* ``engine_speed_rad_s(s, P_wheel, v)``: the engine speed of that choice. The candidates are
  each engine power at its line speed and at speeds across the window; the one of least
  equivalent consumption is kept, so the speed is the line's unless running faster or slower
  saves more in the machines than it costs in the engine (at highway speeds the line's
  1000 rpm would turn MG1 backwards and circulate power through both machines).
* ``max_wheel_torque_n_m(v)``: what the full accelerator asks for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..components.engine import EngineMap
from ..components.isa import IsaMap
from ..components.planetary import (
    PlanetaryParams,
    carrier_speed_window_rad_s,
    reaction_sun_speed_cap_rad_s,
)
from .tables import uniform_interp2


@dataclass(frozen=True)
class PowerSplitTables:
    """The power-split strategy's tables on uniform grids (arrays ``[s, power, speed]``)."""

    line_power_grid_w: np.ndarray
    line_speed_rad_s: np.ndarray
    engine_min_power_w: float
    s_grid: np.ndarray
    wheel_power_grid_w: np.ndarray
    speed_grid_m_s: np.ndarray
    engine_power_w: np.ndarray
    engine_speed_rad_s: np.ndarray
    max_wheel_torque_n_m: np.ndarray


def least_fuel_at_power(engine: EngineMap, power_w: np.ndarray, n_speed: int = 120):
    """(least fuel rate [kg/s], its speed [rad/s]) at which the engine delivers each brake power
    of ``power_w`` [W] (>= 0): ``n_speed`` speeds from idle to maximum, within full load
    (infinite fuel where no speed can)."""
    w = np.linspace(engine.idle_speed_rad_s, engine.max_speed_rad_s, n_speed)
    full = np.interp(w, engine.speed_grid_rad_s, engine.full_load_torque_n_m)
    t = power_w[:, None] / w[None, :]
    fuel = uniform_interp2(
        engine.fuel_rate_kg_s,
        engine.speed_grid_rad_s,
        engine.torque_grid_n_m,
        np.broadcast_to(w, t.shape),
        np.clip(t, 0.0, None),
    )
    fuel = np.where(t <= full[None, :], fuel, np.inf)
    best = np.argmin(fuel, axis=1)
    return fuel[np.arange(len(power_w)), best], w[best]


def best_efficiency_line(engine: EngineMap, power_grid_w: np.ndarray, n_speed: int = 120):
    """Speed [rad/s] that gives each power of ``power_grid_w`` with least fuel, idle to
    maximum speed within full load (:func:`least_fuel_at_power`); made non-decreasing in
    power."""
    best = least_fuel_at_power(engine, power_grid_w, n_speed)[1]
    best[0] = engine.idle_speed_rad_s
    return np.maximum.accumulate(best)


def machine_loss_w(machine: IsaMap, w, t):
    """Loss [W] of a machine at speed ``w`` (either sign) and torque ``t`` (numpy)."""
    t_map = np.where(w >= 0.0, t, -t)
    return uniform_interp2(
        machine.loss_power_w, machine.speed_grid_rad_s, machine.torque_grid_n_m, np.abs(w), t_map
    )


def _envelope(machine: IsaMap, w):
    w_abs = np.abs(w)
    return (
        np.interp(w_abs, machine.speed_grid_rad_s, machine.max_torque_motoring_n_m),
        np.interp(w_abs, machine.speed_grid_rad_s, machine.max_torque_generating_n_m),
    )


def _within(machine: IsaMap, w, t):
    """Whether torque ``t`` at speed ``w`` is inside the machine's envelope and speed range."""
    t_mot, t_gen = _envelope(machine, w)
    motoring = t * w >= 0.0
    limit = np.where(motoring, t_mot, t_gen)
    return (np.abs(t) <= limit + 1e-9) & (np.abs(w) <= machine.max_speed_rad_s)


def build_power_split_tables(
    engine: EngineMap,
    mg1: IsaMap,
    mg2: IsaMap,
    planetary: PlanetaryParams,
    *,
    wheel_radius_m: float,
    battery_discharge_w: float,
    battery_charge_w: float,
    accessory_w: float,
    ev_max_speed_m_s: float,
    full_pedal_discharge_w: float | None = None,
    s_grid: np.ndarray | None = None,
    max_speed_m_s: float = 50.0,
    n_speed: int = 51,
    n_power: int = 46,
    n_engine_power: int = 40,
    n_engine_speed: int = 10,
) -> PowerSplitTables:
    """Tabulate the line, the ECMS engine power and the wheel-torque envelope.

    Parameters
    ----------
    engine, mg1, mg2 : the engine's fuel map and both machines' loss maps
    planetary : the lever, MG2's reduction and the final drive
    wheel_radius_m : [m]
    battery_discharge_w, battery_charge_w : the battery's power limits at the SOC target [W]
        the ECMS plans with
    accessory_w : the electrical accessory at the battery [W]
    ev_max_speed_m_s : above this speed the engine may not be off [m/s]
    full_pedal_discharge_w : the battery's discharge power [W] the full accelerator may ask
        of MG2 (default ``battery_discharge_w``): the whole pack's, where the ECMS plans with
        a share of it
    """
    if full_pedal_discharge_w is None:
        full_pedal_discharge_w = battery_discharge_w
    if s_grid is None:
        s_grid = np.linspace(1.0, 5.0, 17)
    s_n, r_n = planetary.sun_teeth, planetary.ring_teeth
    a = (s_n + r_n) / s_n
    b = r_n / s_n
    g = planetary.mg2_reduction_ratio
    eta_pg = planetary.mesh_efficiency
    eta_fd = planetary.final_drive_efficiency
    k = planetary.final_drive_ratio / wheel_radius_m
    lhv = engine.fuel_lhv_j_kg
    w_full = engine.speed_grid_rad_s
    p_full = engine.full_load_torque_n_m * w_full
    p_e_max = float(np.max(p_full))

    # --- engine line
    line_p = np.linspace(0.0, p_e_max, 61)
    line_w = best_efficiency_line(engine, line_p)
    line_eff = line_p / np.maximum(
        lhv
        * uniform_interp2(
            engine.fuel_rate_kg_s, w_full, engine.torque_grid_n_m, line_w, line_p / line_w
        ),
        1e-12,
    )

    # --- grids [P_wheel, v, P_e]
    v_grid = np.linspace(0.0, max_speed_m_s, n_speed)
    w_r = k * v_grid
    w_lo, w_hi = carrier_speed_window_rad_s(w_r, mg1.max_speed_rad_s, s_n, r_n)
    w_lo = np.maximum(w_lo, engine.idle_speed_rad_s)
    w_hi = np.minimum(w_hi, engine.max_speed_rad_s)
    # engine candidates [v, (P_e, speed)]: each power at its line speed and at n_engine_speed
    # speeds across the window (near the mechanical point MG1 turns slowly and little power
    # circulates through the machines)
    # (no power below where the line reaches 90 % of its best efficiency: the engine does not
    # run where it is poor; electric drive or a higher load covers such demands)
    good = line_eff >= 0.9 * np.max(line_eff)
    min_power = float(line_p[np.argmax(good)])
    p_levels = np.linspace(min_power, p_e_max, n_engine_power)
    w_line = np.clip(np.interp(p_levels, line_p, line_w)[None, :], w_lo[:, None], w_hi[:, None])
    frac = np.linspace(0.0, 1.0, n_engine_speed)
    w_span = w_lo[:, None] + frac[None, :] * np.maximum(w_hi - w_lo, 0.0)[:, None]
    w_e = np.concatenate(
        [
            w_line[:, :, None],
            np.broadcast_to(w_span[:, None, :], (n_speed, n_engine_power, n_engine_speed)),
        ],
        axis=2,
    ).reshape(n_speed, -1)
    p_cand = np.repeat(p_levels, n_engine_speed + 1)
    t_e = p_cand[None, :] / w_e  # [v, candidate]
    full = np.interp(w_e, w_full, engine.full_load_torque_n_m)
    fuel = uniform_interp2(
        engine.fuel_rate_kg_s, w_full, engine.torque_grid_n_m, w_e, np.clip(t_e, 0.0, None)
    )
    t_c = eta_pg * t_e
    t_mg1 = -t_c / a
    w_s = a * w_e - b * w_r[:, None]
    p_mg1 = t_mg1 * w_s + machine_loss_w(mg1, w_s, t_mg1)
    ok_engine = (t_e <= full) & (w_lo[:, None] <= w_hi[:, None]) & _within(mg1, w_s, t_mg1)

    p_max_wheel = eta_fd * (p_e_max + battery_discharge_w)
    p_grid = np.linspace(0.0, p_max_wheel, n_power)
    w_r_safe = np.maximum(w_r, 0.5)
    t_ring = p_grid[:, None] / (eta_fd * w_r_safe[None, :])  # [P, v]
    w_m2 = g * w_r
    t_mg2 = (t_ring[:, :, None] - (b / a) * t_c[None, :, :]) / g  # [P, v, P_e]
    w_m2_3 = np.broadcast_to(w_m2[None, :, None], t_mg2.shape)
    p_mg2 = t_mg2 * w_m2_3 + machine_loss_w(mg2, w_m2_3, t_mg2)
    p_batt = p_mg1[None] + p_mg2 + accessory_w
    ok = (
        ok_engine[None]
        & _within(mg2, w_m2_3, t_mg2)
        & (p_batt <= battery_discharge_w)
        & (p_batt >= -battery_charge_w)
    )
    # electric drive: carrier held, MG1 spins unloaded backwards, MG2 gives all
    w_s_ev = -b * w_r
    t_mg2_ev = t_ring / g
    w_m2_2 = np.broadcast_to(w_m2[None, :], t_mg2_ev.shape)
    p_ev = (
        machine_loss_w(mg1, w_s_ev, 0.0 * w_s_ev)[None, :]
        + t_mg2_ev * w_m2_2
        + machine_loss_w(mg2, w_m2_2, t_mg2_ev)
        + accessory_w
    )
    ok_ev = (
        _within(mg2, w_m2_2, t_mg2_ev)
        & (np.abs(w_s_ev) <= mg1.max_speed_rad_s)[None, :]
        & (v_grid <= ev_max_speed_m_s)[None, :]
        & (p_ev <= battery_discharge_w)
    )

    # beyond every envelope the engine goes to full load as fast as MG1 can still react it
    sun_cap = reaction_sun_speed_cap_rad_s(
        mg1.max_speed_rad_s,
        mg1.max_power_generating_w,
        float(np.max(engine.full_load_torque_n_m)),
        eta_pg,
        s_n,
        r_n,
    )
    w_full_react = np.clip(carrier_speed_window_rad_s(w_r, sun_cap, s_n, r_n)[1], w_lo, w_hi)
    n_s = len(s_grid)
    out = np.empty((n_s, n_power, n_speed))
    w_out = np.empty((n_s, n_power, n_speed))
    w_ev_line = np.clip(np.interp(p_grid, line_p, line_w)[:, None], w_lo[None, :], w_hi[None, :])
    for i, s in enumerate(s_grid):
        cost = np.where(ok, fuel[None] + s * p_batt / lhv, np.inf)
        j = np.argmin(cost, axis=2)
        c_best = np.take_along_axis(cost, j[..., None], axis=2)[..., 0]
        c_ev = np.where(ok_ev, s * p_ev / lhv, np.inf)
        choice = np.where(np.isfinite(c_best), p_cand[j], p_e_max)
        w_choice = np.where(
            np.isfinite(c_best),
            np.take_along_axis(w_e[None], j[..., None], 2)[..., 0],
            w_full_react[None, :],
        )
        ev = np.isfinite(c_ev) & (c_ev <= c_best)
        out[i] = np.where(ev, 0.0, choice)
        # electric drive keeps the speed the line gives the wheel power (what a start aims at)
        w_out[i] = np.where(ev, w_ev_line, w_choice)
    # at rest no wheel power is possible: the first speed takes the next one's choice, so a
    # demand that the filter still holds as the car stops does not ask for full power
    out[:, :, 0] = out[:, :, 1]
    w_out[:, :, 0] = w_out[:, :, 1]

    # --- the full accelerator: engine at full load within the carrier window, MG1 reacting,
    # MG2 at its envelope within what the battery and MG1's generation give it
    w_max_p = w_full[np.argmax(p_full)]
    w_top = np.minimum(w_max_p, w_full_react)
    t_top = np.interp(w_top, w_full, engine.full_load_torque_n_m)
    # MG1 reacts the carrier within its envelope at the sun's speed (torque, then power)
    t_mg1_gen = _envelope(mg1, a * w_top - b * w_r)[1]
    t_c_top = np.minimum(eta_pg * t_top, a * t_mg1_gen)
    p_gen = np.maximum(t_c_top / a * (a * w_top - b * w_r), 0.0)
    t_mg2_env = _envelope(mg2, w_m2)[0]
    t_mg2_bat = 0.9 * (full_pedal_discharge_w - accessory_w + 0.9 * p_gen) / np.maximum(w_m2, 1.0)
    t_ring_max = (b / a) * t_c_top + g * np.minimum(t_mg2_env, t_mg2_bat)
    max_wheel = planetary.final_drive_ratio * eta_fd * t_ring_max
    return PowerSplitTables(
        line_power_grid_w=line_p,
        line_speed_rad_s=line_w,
        engine_min_power_w=min_power,
        s_grid=np.asarray(s_grid, dtype=float),
        wheel_power_grid_w=p_grid,
        speed_grid_m_s=v_grid,
        engine_power_w=out,
        engine_speed_rad_s=w_out,
        max_wheel_torque_n_m=max_wheel,
    )
