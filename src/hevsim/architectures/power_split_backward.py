"""A backward (quasi-static) calculation of the power-split on the same maps and strategy
tables as the forward run: the cross-check of issue 14's acceptance.

The cycle's speed gives, second by second, the wheel force (road load and the equivalent
mass's acceleration) and so the ring torque; the ECMS tables give the engine's power and speed
at the present SOC's equivalence factor; the lever's steady torque balance gives MG1's and
MG2's torques, their maps the electrical power, the battery's resistance model the current and
the SOC. Braking: MG2 regenerates within its envelope and the battery's charge limit above the
regeneration cut-off speed. No driver, no lags, no engine-start cost, no speed loop: what the
forward run adds on top of this is the dynamics.
"""

from __future__ import annotations

import numpy as np

from ..components.battery import (
    battery_current_a,
    max_charge_power_w,
    max_discharge_power_w,
    soc_derivative_per_s,
)
from ..components.body import road_load_force_n
from ..controllers.power_split_tables import machine_loss_w
from ..controllers.tables import uniform_interp2
from ..core import layout as L


def _table3(tables, values, s, p_w, v):
    """Trilinear value of an ``[s, power, speed]`` table (clamped)."""
    si = np.interp(s, tables.s_grid, np.arange(len(tables.s_grid)))
    i = min(int(si), len(tables.s_grid) - 2)
    f = si - i
    lo = uniform_interp2(values[i], tables.wheel_power_grid_w, tables.speed_grid_m_s, p_w, v)
    hi = uniform_interp2(values[i + 1], tables.wheel_power_grid_w, tables.speed_grid_m_s, p_w, v)
    return float(lo + f * (hi - lo))


def backward_run(vehicle, time_s, speed_m_s, initial_soc: float) -> dict[str, float]:
    """Fuel [kg] and battery figures of the quasi-static calculation over a speed trace."""
    from .power_split import ARCHITECTURE

    packing = ARCHITECTURE.pack(vehicle)
    p = packing.p
    tables = packing.maps["split_tables"]
    engine = packing.maps["engine_map"]
    mg1, mg2 = packing.maps["mg1_map"], packing.maps["isa_map"]
    battery = packing.maps["battery_tables"]
    sup = vehicle.split_supervisor
    pg = vehicle.planetary
    a = (pg.sun_teeth + pg.ring_teeth) / pg.sun_teeth
    b = pg.ring_teeth / pg.sun_teeth
    g = pg.mg2_reduction_ratio
    eta = pg.final_drive_efficiency
    k = pg.final_drive_ratio / vehicle.body.wheel_radius_m
    p_acc = vehicle.accessory.battery_power_w
    m_eq = p[L.P_EQUIVALENT_MASS]
    t = np.asarray(time_s, dtype=float)
    v_all = np.asarray(speed_m_s, dtype=float)
    soc = initial_soc
    fuel_kg = 0.0
    chem_j = 0.0
    for i in range(len(t) - 1):
        dt = t[i + 1] - t[i]
        v = 0.5 * (v_all[i] + v_all[i + 1])
        accel = (v_all[i + 1] - v_all[i]) / dt
        force = m_eq * accel + float(
            road_load_force_n(vehicle.body, v, mass_kg=vehicle.test_mass_kg)
        ) * (v > 0.01)
        p_wheel = force * v
        w_r = k * v
        w_m2 = g * w_r
        p_mg1 = 0.0
        if p_wheel > 0.0:
            s = np.clip(
                sup.ecms_equivalence_factor + sup.ecms_soc_gain * (sup.soc_target - soc),
                tables.s_grid[0],
                tables.s_grid[-1],
            )
            p_e = _table3(tables, tables.engine_power_w, s, p_wheel, v)
            t_ring = force / (k * eta)
            if p_e > 1.0:
                w_e = _table3(tables, tables.engine_speed_rad_s, s, p_wheel, v)
                t_e = p_e / w_e
                fuel_kg += dt * float(
                    uniform_interp2(
                        engine.fuel_rate_kg_s,
                        engine.speed_grid_rad_s,
                        engine.torque_grid_n_m,
                        w_e,
                        t_e,
                    )
                )
                t_c = pg.mesh_efficiency * t_e
                t_mg1 = -t_c / a
                w_s = a * w_e - b * w_r
                p_mg1 = t_mg1 * w_s + float(machine_loss_w(mg1, w_s, t_mg1))
                t_mg2 = (t_ring - b / a * t_c) / g
            else:
                p_mg1 = float(machine_loss_w(mg1, -b * w_r, 0.0))
                t_mg2 = t_ring / g
        elif v > sup.regen_min_vehicle_speed_km_h / 3.6 and w_m2 > 1.0:
            t_gen = float(np.interp(w_m2, mg2.speed_grid_rad_s, mg2.max_torque_generating_n_m))
            t_mg2 = max(force / (k * (2.0 - eta) * g), -t_gen)
        else:
            t_mg2 = 0.0
        p_mg2 = t_mg2 * w_m2 + float(machine_loss_w(mg2, w_m2, t_mg2)) * (abs(t_mg2) > 0.05)
        p_batt = p_mg1 + p_mg2 + p_acc
        p_batt = min(p_batt, float(max_discharge_power_w(battery, soc)))
        p_batt = max(p_batt, -float(max_charge_power_w(battery, soc)))
        ocv, r_dis, r_chg = (float(x) for x in battery.lookup(soc))
        current = float(battery_current_a(p_batt, ocv, r_dis, r_chg))
        dsoc = float(soc_derivative_per_s(current, battery))
        charge_rate = current if current >= 0.0 else current * battery.coulombic_efficiency
        chem_j += dt * ocv * charge_rate
        soc += dt * dsoc
    return {"fuel_kg": fuel_kg, "soc_final": soc, "battery_chemical_j": chem_j}


def backward_fuel_corrected_kg(vehicle, time_s, speed_m_s, delta_soc: float = 0.05) -> float:
    """Fuel [kg] at zero net battery energy: three backward runs from the start SOC and
    +-``delta_soc``, fuel regressed on the net chemical energy (as the forward SOC correction)."""
    soc0 = vehicle.initial_soc
    runs = [
        backward_run(vehicle, time_s, speed_m_s, soc0 + d) for d in (-delta_soc, 0.0, delta_soc)
    ]
    energy = np.array([r["battery_chemical_j"] for r in runs])
    fuel = np.array([r["fuel_kg"] for r in runs])
    _, intercept = np.polyfit(energy, fuel, 1)
    return float(intercept)
