"""A backward (quasi-static) calculation of the P2 hybrid on the forward run's own maps, beside
the forward run: the cycle's speed at 1 s steps gives the wheel torque; the schedule's gear at
light pedal, a locked converter and the gear and final-drive efficiencies take it to the machine
shaft; at each step the same equivalent-consumption choice as the forward SCU (electric drive or
the best of 17 engine-torque splits, ``fuel + s P_elec / LHV``) picks the engine and machine
torques, the machine's window is within the pack's power limits, the pack's losses are its own
resistances', regeneration takes what the machine's window allows, and the equivalence factor
``s`` is found by bisection so that the battery ends where it started (charge sustaining, so no
SOC correction is needed). A second column chooses the gear with the split at each step (ECMS
over the gear, quasi-static: no hysteresis, shifts free), what the gear choice is worth at
most. No dynamics, no start costs, no converter slip, no shift losses, no hysteresis: the
difference to the forward figure is what the forward plant and its real-time
controllers cost on the same maps.

Run from the repository root::

    PYTHONPATH=src python benchmarks/p2_backward.py [cycles ...]
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import hevsim  # noqa: E402
from hevsim.components import maps  # noqa: E402
from hevsim.components.battery_kernels import battery_power_limits  # noqa: E402
from hevsim.components.isa_kernels import isa_limits  # noqa: E402
from hevsim.controllers.tables import uniform_interp2  # noqa: E402
from hevsim.core import layout as L  # noqa: E402
from hevsim.core.interp import lookup1  # noqa: E402
from hevsim.optimal.dp import _steps  # noqa: E402
from hevsim.sim.config import SimulationConfig  # noqa: E402
from hevsim.sim.pack import pack  # noqa: E402
from hevsim.units import km_per_l_to_mpg_us  # noqa: E402

N_SPLIT = 16


def battery_chemical_power_w(p, tab, soc, p_terminal_w):
    """The chemical power [W] behind terminal power ``p_terminal_w`` (> 0 discharging) of the
    forward run's pack at ``soc``: its open-circuit voltage and internal resistances (a
    constant 95 % each way, as this calculation had before, halved the forward pack's loss)."""
    ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    r_dis = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    r_chg = lookup1(tab, p, L.T_BATTERY_R_CHG, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    dis = np.maximum(p_terminal_w, 0.0)
    chg = np.maximum(-p_terminal_w, 0.0)
    i_dis = (ocv - np.sqrt(np.maximum(ocv * ocv - 4.0 * r_dis * dis, 0.0))) / (2.0 * r_dis)
    i_chg = (-ocv + np.sqrt(ocv * ocv + 4.0 * r_chg * chg)) / (2.0 * r_chg)
    return ocv * (i_dis - i_chg)


def backward_fuel_kg(
    vehicle,
    cycle_name: str,
    s_factor: float,
    details: dict | None = None,
    gear_choice: str = "schedule",
):
    """(fuel [kg], net battery chemical energy [J], distance [m]) of the backward run at
    equivalence factor ``s_factor``, the gear the light-pedal schedule's or (``gear_choice``
    "ecms") the one of least equivalent fuel at each step; ``details``, when given, receives
    the per-step arrays (engine speed, torque and fuel rate, machine torque, input torque,
    gear, battery power)."""
    cycle = hevsim.load_cycle(cycle_name)
    run = pack(vehicle, cycle, SimulationConfig())
    p = run.p
    em = maps.engine_map(vehicle.engine)
    im = maps.isa_map(vehicle.isa)
    gb = vehicle.gearbox
    _, _, v, accel, sin_g, cos_g = _steps(cycle, 1.0)
    r_w = vehicle.body.wheel_radius_m
    m_eq = p[L.P_EQUIVALENT_MASS]
    f_road = (
        p[L.P_CRR] * p[L.P_MASS] * p[L.P_GRAVITY] * cos_g * (v > 0.05)
        + p[L.P_DRAG_AREA] * v * v
        + p[L.P_MASS] * p[L.P_GRAVITY] * sin_g
    )
    t_wheel = (m_eq * accel + f_road) * r_w
    # the schedule's gear at light pedal
    scheduled = np.ones_like(v, dtype=int)
    for v_up in vehicle.shift_schedule.upshift_light_km_h:
        scheduled += (3.6 * v > v_up).astype(int)
    soc = vehicle.battery.initial_soc
    p_dis, p_chg = battery_power_limits(p, run.tab, soc)
    lhv = em.fuel_lhv_j_kg

    def loss(wq, tq):
        return uniform_interp2(im.loss_power_w, im.speed_grid_rad_s, im.torque_grid_n_m, wq, tq)

    def fuel(wq, tq):
        rate = uniform_interp2(em.fuel_rate_kg_s, em.speed_grid_rad_s, em.torque_grid_n_m, wq, tq)
        return np.maximum(rate, 0.0)

    def in_gear(gear):
        """Per step: (equivalent cost [kg/s], fuel rate, electrical power, engine on, machine
        speed, engine torque, machine torque, input torque) with ``gear`` engaged."""
        ratio = np.asarray(gb.gear_ratios)[gear - 1]
        eta_g = np.asarray(gb.gear_efficiencies)[gear - 1]
        eta_fd = gb.final_drive_efficiency
        w = ratio * gb.final_drive_ratio / r_w * v
        t_in = np.where(
            t_wheel > 0.0,
            t_wheel / (gb.final_drive_ratio * eta_fd * ratio * eta_g),
            t_wheel * eta_fd * eta_g / (gb.final_drive_ratio * ratio),
        )
        t_in += gb.spin_loss_torque_n_m * (w > 1.0)
        # the machine's window within the battery's power limits at the starting SOC, as the
        # forward SCU's (the machine's own 35 kW envelope alone let electric drive reach
        # 223 N m at 1500 rpm where the 27 kW the pack gives allows 155 N m)
        t_gen, t_mot = np.array([isa_limits(p, run.tab, wi, p_dis, p_chg) for wi in w]).T
        t_gen = -t_gen
        moving = v > 0.05
        # regeneration (and coasting) below zero input torque: the machine alone, in its window
        t_m = np.where(t_in < 0.0, np.maximum(t_in, -t_gen), 0.0)
        # traction: electric drive against the splits of the engine running at the shaft's speed
        traction = (t_in > 0.0) & moving
        w_e = np.maximum(w, em.idle_speed_rad_s)
        full = np.interp(w_e, em.speed_grid_rad_s, em.full_load_torque_n_m)
        best_cost = np.where(t_in <= t_mot, s_factor * (t_in * w + loss(w, t_in)) / lhv, np.inf)
        best_te = np.zeros_like(v)
        for i in range(N_SPLIT + 1):
            t_e = full * i / N_SPLIT
            t_mi = t_in - t_e
            ok = (t_mi >= -t_gen) & (t_mi <= t_mot)
            cost = fuel(w_e, t_e) + s_factor * (t_mi * w_e + loss(w_e, t_mi)) / lhv
            better = ok & (cost < best_cost)
            best_cost = np.where(better, cost, best_cost)
            best_te = np.where(better, t_e, best_te)
        engine = traction & (best_te > 0.0)
        t_m = np.where(traction, t_in - best_te, t_m)
        w_m = np.where(engine, w_e, w)
        fuel_rate = np.where(engine, fuel(w_e, best_te), 0.0)
        p_elec = np.where(moving, t_m * w_m + loss(w_m, t_m), 0.0) + p[L.P_ACCESSORY_ELEC_POWER]
        cost = np.where(traction & ~np.isfinite(best_cost), np.inf, 0.0)
        cost = cost + fuel_rate + s_factor * p_elec / lhv
        return cost, fuel_rate, p_elec, engine, w_m, np.where(engine, best_te, 0.0), t_m, t_in

    if gear_choice == "schedule":
        gear = scheduled
        cost, fuel_rate, p_elec, engine, w_m, t_e, t_m, t_in = in_gear(gear)
    else:
        # each step in the gear of least equivalent fuel among those the speed allows (the
        # engine's speed range; first gear always): quasi-static, so no hysteresis
        w_max = vehicle.engine.max_speed_rpm * np.pi / 30.0
        n = len(gb.gear_ratios)
        runs = [in_gear(np.full_like(scheduled, k)) for k in range(1, n + 1)]
        costs = np.array([r_[0] for r_ in runs])
        for k in range(1, n):
            w_k = gb.gear_ratios[k] * gb.final_drive_ratio / r_w * v
            costs[k][(w_k < em.idle_speed_rad_s) | (w_k > w_max)] = np.inf
        best = np.argmin(costs, axis=0)
        gear = best + 1
        pick = np.arange(len(v))
        cost, fuel_rate, p_elec, engine, w_m, t_e, t_m, t_in = (
            np.array([r_[j] for r_ in runs])[best, pick] for j in range(8)
        )
        engine = engine.astype(bool)
    chem = battery_chemical_power_w(p, run.tab, soc, p_elec)
    distance = float(np.sum(v))
    if details is not None:
        details.update(
            engine=engine,
            w=w_m,
            t_e=t_e,
            fuel_rate=fuel_rate,
            t_m=t_m,
            t_in=t_in,
            gear=gear,
            p_elec=p_elec,
            chem=chem,
            v=v,
        )
    return float(np.sum(fuel_rate)), float(np.sum(chem)), distance


def charge_sustaining(vehicle, cycle_name: str, gear_choice: str = "schedule"):
    """Backward fuel [kg] and distance [m] at the ``s`` that balances the battery."""
    lo, hi = 0.5, 8.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        _, chem, _ = backward_fuel_kg(vehicle, cycle_name, mid, gear_choice=gear_choice)
        # a higher s charges more: the battery's net draw falls
        lo, hi = (mid, hi) if chem > 0.0 else (lo, mid)
    fuel_kg, chem, distance = backward_fuel_kg(
        vehicle, cycle_name, 0.5 * (lo + hi), gear_choice=gear_choice
    )
    return fuel_kg, distance, 0.5 * (lo + hi), chem


def main(argv: list[str]) -> int:
    cycles = argv or ["ftp75", "hwfet"]
    vehicle = hevsim.load_vehicle("explorer_hev")
    density = maps.engine_map(vehicle.engine).fuel_density_kg_l
    head = ("cycle", "forward mpg (SOC-corr.)", "backward mpg", "s", "forward/backward")
    print(
        f"{head[0]:8} {head[1]:>24} {head[2]:>13} {head[3]:>5} {head[4]:>17} "
        f"{'backward, ECMS gear mpg':>24} {'its shifts/km':>13}"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cycle in cycles:
            fwd = hevsim.simulate(vehicle, cycle, SimulationConfig(on_trace_miss="ignore")).summary
            fwd_mpg = km_per_l_to_mpg_us(fwd["fuel_economy_corrected_km_per_l"])
            fuel_kg, distance_m, s_factor, _ = charge_sustaining(vehicle, cycle)
            bwd_mpg = km_per_l_to_mpg_us(distance_m / 1000.0 / (fuel_kg / density))
            # the gear chosen with the split at each step (no hysteresis, shifts free)
            fuel_g, _, s_g, _ = charge_sustaining(vehicle, cycle, "ecms")
            gears: dict = {}
            backward_fuel_kg(vehicle, cycle, s_g, gears, "ecms")
            shifts_per_km = np.count_nonzero(np.diff(gears["gear"])) / (distance_m / 1000.0)
            gear_mpg = km_per_l_to_mpg_us(distance_m / 1000.0 / (fuel_g / density))
            print(
                f"{cycle:8} {fwd_mpg:24.2f} {bwd_mpg:13.2f} {s_factor:5.2f} "
                f"{fwd_mpg / bwd_mpg:17.3f} {gear_mpg:24.2f} {shifts_per_km:13.1f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
