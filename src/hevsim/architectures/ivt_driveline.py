"""What the paper's two architectures share: an input shaft (engine, flywheel, and in the
hybrid the ISA) joined to the vehicle by the IVT, its clutch and the final drive (paper §3,
§4.1, eqs. 1-4), packed from the engine, IVT, body, driver and supervisor components.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..components import maps
from ..components.body import equivalent_mass_kg
from ..components.body_kernels import STATES as BODY_STATES
from ..components.body_kernels import (
    body_lags_and_audit,
    brake_force,
    clamp_vehicle_at_rest,
    pack_body,
    road_load_forces,
)
from ..components.engine_kernels import LOG_CHANNELS as ENGINE_LOG
from ..components.engine_kernels import STATES as ENGINE_STATES
from ..components.engine_kernels import (
    clamp_shaft_at_rest,
    engine_on_shaft,  # noqa: F401 (re-exported: the architectures import it from here)
    pack_engine,
)
from ..components.grids import grid_descriptor
from ..components.ivt_kernels import LOG_CHANNELS as IVT_LOG
from ..components.ivt_kernels import STATES as IVT_STATES
from ..components.ivt_kernels import (
    clutch_lock_finish,
    clutch_lock_state,
    clutch_may_stick,
    ivt_shaft_dynamics,
    pack_ivt,
)
from ..controllers.driver_kernels import pack_driver
from ..controllers.tables import build_supervisor_tables
from ..core import layout as L
from ..core.assemble import template
from ..core.jit import inline_kernel
from ..core.table_cache import disk_cached
from ..units import RAD_S_PER_RPM
from .base import ControlInterface, set_tolerances


@inline_kernel
def shaft_to_vehicle(x, u, p, tab, dx, aux, t_drive, fade_w):
    """The input shaft under net torque ``t_drive`` [N m], joined to the vehicle by the IVT,
    its clutch and the final drive (eqs. 1-4), against the road load and the brakes: writes
    both bodies' derivatives, the driveline's and the body's lags and audit terms and sensors."""
    v = x[L.X_VEHICLE_SPEED]
    f_roll, f_aero, f_grade = road_load_forces(
        p, v, u[L.U_GRADE_SIN], u[L.U_GRADE_COS], u[L.U_AIR_DENSITY_RATIO]
    )
    f_brake = brake_force(p, x, v)
    f_res = f_roll + f_aero + f_grade + f_brake
    t_c, t_loss, slip, t_out_max, load = ivt_shaft_dynamics(
        x, u, p, tab, dx, t_drive, f_res, fade_w, aux[L.A_IVT_LOAD]
    )
    body_lags_and_audit(x, u, p, dx, v, f_roll, f_aero, f_grade, f_brake)
    aux[L.A_IVT_LOSS] = t_loss
    aux[L.A_CLUTCH_TORQUE] = t_c
    aux[L.A_SLIP_SPEED] = slip
    aux[L.A_OUTPUT_MAX_TORQUE] = t_out_max
    aux[L.A_RESISTANCE_FORCE] = f_res
    aux[L.A_IVT_LOAD] = load


@template(inline=True)
def ivt_interval_events(x, u, p, tab, aux, work, status):
    """Events at a communication point: the clutch locks or unlocks (a slow slip locks if
    the locked torque would be within the capacity: Karnopp's stick condition, tried with the
    architecture's own derivative), and the vehicle and the shaft stop at rest."""
    decided, slip, capacity, k = clutch_lock_state(x, u, p, aux, status)
    if not decided:
        would_hold = False
        if clutch_may_stick(u, capacity, slip):
            u[L.U_CLUTCH_LOCKED] = 1.0
            plant_derivatives(x, u, p, tab, work[3], aux)  # noqa: F821 (bound per architecture)
            u[L.U_CLUTCH_LOCKED] = 0.0
            would_hold = abs(aux[L.A_CLUTCH_TORQUE]) < 0.98 * capacity
        clutch_lock_finish(x, u, p, status, slip, capacity, k, would_hold)
    clamp_vehicle_at_rest(x, p, status)
    clamp_shaft_at_rest(x, p)


@lru_cache(maxsize=16)
@disk_cached("supervisor_tables")
def supervisor_tables(engine_params, ivt_params, wheel_radius_m, accessory_mech_power_w):
    """The baseline strategy's optimal operating line and wheel-torque envelope (cached)."""
    return build_supervisor_tables(
        maps.engine_map(engine_params),
        maps.ivt_map(ivt_params),
        wheel_radius_m=wheel_radius_m,
        final_drive_ratio=ivt_params.final_drive_ratio,
        final_drive_efficiency=ivt_params.final_drive_efficiency,
        ratio_max=ivt_params.ratio_max,
        accessory_mech_power_w=accessory_mech_power_w,
    )


def mechanical_accessory_w(vehicle) -> float:
    """The accessory's power on the engine shaft [W] (zero when it is electrical)."""
    return vehicle.accessory.power_w if vehicle.accessory.kind == "mechanical" else 0.0


def pack_engine_of(vehicle, packing) -> None:
    """The engine on the input shaft."""
    engine_map = maps.engine_map(vehicle.engine)
    packing.maps["engine_map"] = engine_map
    pack_engine(vehicle.engine, engine_map, packing.p, packing.tables, vehicle.engine_thermal)
    packing.p[L.P_ACCESSORY_MECH_POWER] = mechanical_accessory_w(vehicle)


def pack_ivt_of(vehicle, packing) -> None:
    """The IVT, clutch and final drive; the equivalent mass reflects the wheels and the IVT
    output (paper Table 5, §4.1)."""
    ivt_map = maps.ivt_map(vehicle.ivt)
    packing.maps["ivt_map"] = ivt_map
    pack_ivt(vehicle.ivt, ivt_map, packing.p, packing.tables)


def pack_body_of(vehicle, packing) -> None:
    """The body and its road load; the translating mass with the wheels and IVT output."""
    body = vehicle.body
    p = packing.p
    pack_body(body, vehicle.test_mass_kg, p)
    p[L.P_EQUIVALENT_MASS] = equivalent_mass_kg(
        body,
        vehicle.ivt.output_inertia_kg_m2,
        vehicle.ivt.final_drive_ratio,
        mass_kg=vehicle.test_mass_kg,
    )


def pack_driver_of(vehicle, packing) -> None:
    """The PID driver (paper Table 6)."""
    pack_driver(vehicle.driver, packing.p)


def pack_brakes_fuel_cut_idle(sup, p) -> None:
    """What every engine strategy reads: the brakes at full pedal, the overrun fuel cut and
    its resume speed, and the ECU's idle-speed gains."""
    p[L.P_BRAKE_MAX_TORQUE] = sup.max_brake_torque_n_m
    p[L.P_FUEL_CUT_SPEED] = sup.fuel_cut_speed_rpm * RAD_S_PER_RPM
    p[L.P_FUEL_RESUME_SPEED] = sup.fuel_resume_speed_rpm * RAD_S_PER_RPM
    p[L.P_FUEL_CUT_VEHICLE_SPEED] = sup.fuel_cut_min_vehicle_speed_km_h / 3.6
    p[L.P_FUEL_CUT_DELAY] = sup.fuel_cut_delay_s
    p[L.P_IDLE_KP] = sup.idle_kp_n_m_per_rad_s
    p[L.P_IDLE_KI] = sup.idle_ki_n_m_per_rad


def planning_engine(vehicle):
    """The engine the strategy's tables plan on: the vehicle's, its stratified charge ending
    ``supervisor.stratified_torque_margin`` below its BMEP limit (the plant keeps the limit).

    The optimal line of a stratified engine runs along that limit, past which the fuel jumps
    (homogeneous, throttled); while the demand rises the speed target lags it, and the torque
    that makes up the power crossed the limit: the baseline burnt 16 of its 286 g on 10-15 there
    (``benchmarks/operating_points.py``). The margin keeps a reserve of torque in the mode."""
    margin = vehicle.supervisor.stratified_torque_margin
    if margin == 0.0:
        return vehicle.engine
    engine = vehicle.engine
    return engine.model_copy(
        update={"stratified_max_bmep_bar": engine.stratified_max_bmep_bar * (1.0 - margin)}
    )


def pack_supervisor_of(vehicle, packing) -> None:
    """What every IVT strategy reads: fuel cut, idle and governor gains, the engine-speed
    target's rate limits, and the baseline's optimal-line tables."""
    sup = vehicle.supervisor
    p = packing.p
    tables = supervisor_tables(
        planning_engine(vehicle),
        vehicle.ivt,
        vehicle.body.wheel_radius_m,
        mechanical_accessory_w(vehicle),
    )
    packing.maps["tables"] = tables
    pack_brakes_fuel_cut_idle(sup, p)
    p[L.P_GOVERNOR_GAIN] = sup.governor_gain_n_m_per_rad_s
    p[L.P_TARGET_RATE_UP] = sup.engine_speed_rate_up_rpm_s * RAD_S_PER_RPM
    p[L.P_TARGET_RATE_DOWN] = sup.engine_speed_rate_down_rpm_s * RAD_S_PER_RPM
    p[L.P_POWER_FILTER_TAU] = sup.power_filter_s
    p[L.P_V_GRID0], p[L.P_V_INV_DV] = grid_descriptor(tables.speed_grid_m_s, "SCU speed")
    p[L.P_PW_GRID0], p[L.P_PW_INV_DPW] = grid_descriptor(tables.wheel_power_grid_w, "SCU power")
    packing.tables[L.T_MAX_WHEEL_TORQUE] = tables.max_wheel_torque_n_m
    packing.tables[L.T_OPTIMAL_SPEED] = tables.optimal_speed_rad_s


IVT_COMPONENTS = (pack_engine_of, pack_ivt_of, pack_body_of, pack_driver_of, pack_supervisor_of)

#: log channels of the engine-and-IVT driveline, and the supervisor's engine-speed target
IVT_CHANNELS = ENGINE_LOG + IVT_LOG + ("engine_speed_target_rad_s",)


def ivt_initial_state(vehicle, v0_m_s, packing) -> None:
    """Engine at idle (or at 1500 rpm through the ratio when the cycle starts rolling),
    clutch engaged and locked; the solver's tolerances of the components' states."""
    x0 = packing.x0
    p = packing.p
    engine_map = packing.maps["engine_map"]
    k = p[L.P_FINAL_DRIVE_RATIO] / vehicle.body.wheel_radius_m
    x0[L.X_INPUT_SPEED] = engine_map.idle_speed_rad_s
    x0[L.X_VEHICLE_SPEED] = v0_m_s
    x0[L.X_CLUTCH] = 1.0
    x0[L.X_RATIO] = 0.0
    if v0_m_s > 0.0:
        x0[L.X_RATIO] = min(vehicle.ivt.ratio_max, k * v0_m_s / (1500.0 * RAD_S_PER_RPM))
        x0[L.X_INPUT_SPEED] = k * v0_m_s / x0[L.X_RATIO]
    set_tolerances(packing, ENGINE_STATES, IVT_STATES, BODY_STATES)


# --------------------------------------------------------------------------------------------
# What a user's supervisory controller commands and reads on the paper's IVT vehicles


def ivt_sensors(stepped) -> dict[str, float]:
    """The IVT vehicles' own sensors at a tick: engine, IVT, clutch, and the ISA and battery
    where there are (SOC and voltage NaN, ISA torques zero without)."""
    from ..components.battery_kernels import battery_power_limits
    from ..components.isa_kernels import isa_limits

    run, x, p = stepped.run, stepped.x, stepped.run.p
    w = float(x[L.X_INPUT_SPEED])
    engine = run.engine_map
    battery = run.battery_tables
    if battery is not None:
        soc = float(x[L.X_SOC])
        voltage = float(np.interp(soc, battery.soc_grid, battery.ocv_v)) - float(
            x[L.X_POLARISATION]
        )
        p_dis, p_chg = battery_power_limits(p, run.tab, soc, float(x[L.X_BATTERY_TEMP_K]))
        t_min, t_max = isa_limits(p, run.tab, max(w, 0.0), p_dis, p_chg)
        t_isa = float(x[L.X_ISA_TORQUE])
    else:
        soc = voltage = math.nan
        t_min = t_max = t_isa = 0.0
    return {
        "engine_speed_rad_s": w,
        "ratio": float(x[L.X_RATIO]),
        "clutch_engagement": float(x[L.X_CLUTCH]),
        "engine_full_load_n_m": engine_full_load_n_m(engine, w),
        "soc": soc,
        "battery_voltage_v": voltage,
        "isa_torque_n_m": t_isa,
        "isa_torque_min_n_m": float(t_min),
        "isa_torque_max_n_m": float(t_max),
    }


def engine_full_load_n_m(engine_map, w_rad_s: float) -> float:
    """The engine's full-load torque at ``w_rad_s`` [N m] (zero speed below zero)."""
    return float(
        np.interp(max(w_rad_s, 0.0), engine_map.speed_grid_rad_s, engine_map.full_load_torque_n_m)
    )


def ivt_limits(p) -> dict[str, tuple[float, float]]:
    """The range of each numeric command of the IVT vehicles."""
    isa = float(p[L.P_ISA_MAX_TORQUE])
    return {
        "engine_torque_n_m": ENGINE_TORQUE_RANGE_N_M,
        "ratio": (float(p[L.P_RATIO_MIN]), float(p[L.P_RATIO_MAX])),
        "brake_torque_n_m": (0.0, float(p[L.P_BRAKE_MAX_TORQUE])),
        "isa_torque_n_m": (-isa, isa),
        "clutch": (0.0, 1.0),
    }


#: the engine torque a controller may ask for [N m] (the ECU saturates it to the map)
ENGINE_TORQUE_RANGE_N_M = (-1000.0, 2000.0)

#: the commands and sensors of conventional_ivt and p1_ivt (the paper's SCU, §4.2)
IVT_CONTROL = ControlInterface(
    commands=(
        ("engine_torque_n_m", L.R_ENGINE_TORQUE),
        ("ratio", L.R_RATIO),
        ("brake_torque_n_m", L.R_BRAKE_TORQUE),
        ("isa_torque_n_m", L.R_ISA_TORQUE),
        ("clutch", L.R_CLUTCH),
        ("fuel_on", L.R_FUEL_ON),
        ("engine_on", L.R_ENGINE_ON),
    ),
    required=("engine_torque_n_m", "ratio", "brake_torque_n_m"),
    sensors=(
        "engine_speed_rad_s",
        "ratio",
        "clutch_engagement",
        "engine_full_load_n_m",
        "soc",
        "battery_voltage_v",
        "isa_torque_n_m",
        "isa_torque_min_n_m",
        "isa_torque_max_n_m",
    ),
    defaults=(("isa_torque_n_m", 0.0), ("clutch", 1.0), ("fuel_on", 1.0), ("engine_on", 1.0)),
    limits=ivt_limits,
    read=ivt_sensors,
)
