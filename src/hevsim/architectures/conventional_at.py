"""A conventional car with a stepped automatic: engine - torque converter with lock-up -
N-speed planetary automatic - final drive (issue 14).

Three bodies: the engine with the impeller, the turbine with the gearbox input, and the
vehicle (see :mod:`hevsim.components.automatic_kernels`). Controllers:

* SCU (8 ms, ours): engine torque from the pedal's wheel-torque demand through the actual
  ratio and the converter's torque ratio; gear choice by the shift schedule (vehicle speed and
  filtered pedal, hysteresis, no reversal within the least time in gear); lock-up request;
  overrun fuel cut above the fuel-cut speed; idle through the ECU's idle control.
* TCU (8 ms): runs each shift (torque phase, inertia phase) and the lock-up clutch.
* ECU and BCU (1 kHz): as the paper's baseline.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..components import maps
from ..components.automatic_kernels import AUDIT_TERMS as AT_AUDIT
from ..components.automatic_kernels import (
    KIND_AMT,
    P_GB_KIND,
    P_INERTIA_PHASE,
    P_LOCKUP_CAPACITY,
    P_LOCKUP_INV_SLIP,
    P_N_GEARS,
    P_TORQUE_PHASE,
    P_TURBINE_INERTIA,
    amt_engine_torque,
    automatic_dynamics,
    converter_torques,
    gear_ratio,
    pack_converter,
    pack_gearbox,
    pack_launch_clutch,
    shift_events,
    shift_torque_reduction,
    tcu_step,
    vehicle_stop_with_turbine,
)
from ..components.automatic_kernels import LOG_CHANNELS as AT_LOG
from ..components.automatic_kernels import STATES as AT_STATES
from ..components.body import equivalent_mass_kg
from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import STATES as BODY_STATES
from ..components.body_kernels import (
    bcu_step,
    body_lags_and_audit,
    brake_force,
    pack_body,
    road_load_forces,
)
from ..components.engine_kernels import AUDIT_TERMS as ENGINE_AUDIT
from ..components.engine_kernels import LOG_CHANNELS as ENGINE_LOG
from ..components.engine_kernels import STATES as ENGINE_STATES
from ..components.engine_kernels import clamp_shaft_at_rest, ecu_step
from ..components.grids import grid_descriptor
from ..components.launch_clutch import LaunchClutchParams
from ..components.torque_converter import converter_curves, converter_torques_n_m
from ..controllers.driver_kernels import driver_step
from ..controllers.supervisor_kernels import (
    driver_demand,
    filter_demand,
    fuel_cut_allowed,
    write_requests,
)
from ..core import layout as L
from ..core.interp import lookup2, sat_unit
from ..core.jit import inline_kernel, kernel
from ..units import RAD_S_PER_RPM
from .base import Architecture, ControlInterface, set_tolerances
from .fuel import fuel_summary
from .ivt_driveline import (
    ENGINE_TORQUE_RANGE_N_M,
    engine_full_load_n_m,
    engine_on_shaft,
    pack_brakes_fuel_cut_idle,
    pack_driver_of,
    pack_engine_of,
)

#: the SCU's own parameter slots (after the driveline's, P_ARCH + 11 ..)
P_MIN_TIME_IN_GEAR = L.P_ARCH + 11  # [s]
P_PEDAL_FILTER_TAU = L.P_ARCH + 12  # [s]
P_LOCKUP_MIN_GEAR = L.P_ARCH + 13
P_LOCKUP_MIN_SPEED = L.P_ARCH + 14  # [m/s]
P_LOCKUP_MAX_PEDAL = L.P_ARCH + 15
#: its controller memory (C_ARCH + i)
C_GEAR_CMD = L.C_ARCH + 0  # gear the SCU asks for (sim.pack starts it at the initial gear)
C_TIME_IN_GEAR = L.C_ARCH + 1  # since the SCU last changed its gear [s]
C_LAST_SHIFT_DIR = L.C_ARCH + 2  # +1 up, -1 down
C_PEDAL_FILT = L.C_ARCH + 3

#: an AMT's clutch engagement above which the drive is back after a shift [-]
AMT_CLOSED = 0.95

#: the speed grid of the wheel-torque envelope [m/s]
ENVELOPE_SPEED_GRID_M_S = np.linspace(0.0, 70.0, 141)


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``."""
    w, fade_w, t_engine, t_accessory = engine_on_shaft(x, u, p, tab, dx, aux)
    v = x[L.X_VEHICLE_SPEED]
    f_roll, f_aero, f_grade = road_load_forces(
        p, v, u[L.U_GRADE_SIN], u[L.U_GRADE_COS], u[L.U_AIR_DENSITY_RATIO]
    )
    f_brake = brake_force(p, x, v)
    f_res = f_roll + f_aero + f_grade + f_brake
    t_out, t_in, t_p = automatic_dynamics(
        x, u, p, tab, dx, aux, t_engine - t_accessory, f_res, p[L.P_INV_INPUT_INERTIA]
    )
    body_lags_and_audit(x, u, p, dx, v, f_roll, f_aero, f_grade, f_brake)
    dx[L.X_E_ACCESSORY] = t_accessory * w
    aux[L.A_CLUTCH_TORQUE] = t_out
    aux[L.A_RESISTANCE_FORCE] = f_res


@kernel
def scheduled_gear(cs, p, tab, v, pedal, dt, pedal_now):
    """The shift schedule: one gear up above the upshift line, one down below the downshift
    line (both linear in the filtered pedal); a shift reversing the last one waits. An AMT's
    every shift interrupts the drive: it waits after any shift, and a downshift, once the
    filtered pedal crosses a line, goes straight to the lowest gear whose line the pedal held
    now (``pedal_now``, if higher) crosses: a kickdown is one interruption, not several."""
    gear = cs[C_GEAR_CMD]
    cs[C_TIME_IN_GEAR] += dt
    n = p[P_N_GEARS]
    may_up = cs[C_LAST_SHIFT_DIR] >= 0.0 or cs[C_TIME_IN_GEAR] >= p[P_MIN_TIME_IN_GEAR]
    may_down = cs[C_LAST_SHIFT_DIR] <= 0.0 or cs[C_TIME_IN_GEAR] >= p[P_MIN_TIME_IN_GEAR]
    if p[P_GB_KIND] > KIND_AMT - 0.5:
        if cs[C_TIME_IN_GEAR] < p[P_MIN_TIME_IN_GEAR]:
            return gear
        low = gear
        v_down = lookup2(tab, p, L.T_DOWNSHIFT_SPEED, 1.0, 1.0, 0.0, 1.0, gear - 1.0, pedal)
        if gear > 1.0 and v < v_down:
            kick = pedal_now if pedal_now > pedal else pedal
            low -= 1.0
            while low > 1.0:
                v_down = lookup2(tab, p, L.T_DOWNSHIFT_SPEED, 1.0, 1.0, 0.0, 1.0, low - 1.0, kick)
                if v >= v_down:
                    break
                low -= 1.0
        if low < gear:
            cs[C_GEAR_CMD] = low
            cs[C_TIME_IN_GEAR] = 0.0
            cs[C_LAST_SHIFT_DIR] = -1.0
            return low
    if gear < n and may_up:
        v_up = lookup2(tab, p, L.T_UPSHIFT_SPEED, 1.0, 1.0, 0.0, 1.0, gear, pedal)
        if v > v_up:
            cs[C_GEAR_CMD] = gear + 1.0
            cs[C_TIME_IN_GEAR] = 0.0
            cs[C_LAST_SHIFT_DIR] = 1.0
            return gear + 1.0
    if gear > 1.0 and may_down:
        v_down = lookup2(tab, p, L.T_DOWNSHIFT_SPEED, 1.0, 1.0, 0.0, 1.0, gear - 1.0, pedal)
        if v < v_down:
            cs[C_GEAR_CMD] = gear - 1.0
            cs[C_TIME_IN_GEAR] = 0.0
            cs[C_LAST_SHIFT_DIR] = -1.0
            return gear - 1.0
    return gear


@inline_kernel
def filtered_pedal(cs, x, p, acc, dt):
    """The accelerator pedal as the schedule and the lock-up read it (filtered) [-].

    An AMT's shift interrupts the drive from the SCU's request (torque phase, inertia phase)
    until its clutch has closed again: the driver's pedal reacts to that gap, which is no
    request for another gear, so the filter holds through it."""
    t_in_gear = cs[C_TIME_IN_GEAR]
    in_gap = t_in_gear < p[P_TORQUE_PHASE] + p[P_INERTIA_PHASE] or x[L.X_CLUTCH] < AMT_CLOSED
    if not (p[P_GB_KIND] > KIND_AMT - 0.5 and t_in_gear < p[P_MIN_TIME_IN_GEAR] and in_gap):
        cs[C_PEDAL_FILT] += (acc - cs[C_PEDAL_FILT]) * dt / (p[P_PEDAL_FILTER_TAU] + dt)
    return cs[C_PEDAL_FILT]


@kernel
def demand_in_gear(x, p, tab, gear, pedal, t_out_dem):
    """:func:`automatic_demand` once the gear is chosen (by the schedule or a strategy)."""
    v = x[L.X_VEHICLE_SPEED]
    w = x[L.X_INPUT_SPEED]
    w_t = x[L.X_TURBINE_SPEED]
    w_out = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS] * v
    lockup = 0.0
    if gear >= p[P_LOCKUP_MIN_GEAR] and v >= p[P_LOCKUP_MIN_SPEED]:
        if pedal <= p[P_LOCKUP_MAX_PEDAL]:
            lockup = 1.0
    g = gear_ratio(p, tab, gear)
    if w_out > 1.0:
        g = w_t / w_out
    t_p, t_tc = converter_torques(p, tab, w, w_t)
    c_lu = x[L.X_CLUTCH]
    t_lu = c_lu * p[P_LOCKUP_CAPACITY] * sat_unit((w - w_t) * p[P_LOCKUP_INV_SLIP])
    t_turbine_dem = t_out_dem / g
    tr = t_tc / t_p if t_p > 1.0 and t_tc > 0.0 else 1.0
    share_lu = c_lu if c_lu < 1.0 else 1.0
    t_in_dem = t_turbine_dem * (share_lu + (1.0 - share_lu) / tr)
    return gear, lockup, t_in_dem, g, share_lu, t_tc + t_lu


@kernel
def automatic_demand(cs, x, acc, p, tab, dt, t_out_dem):
    """Gear (the schedule), lock-up, and the torque [N m] the input shaft must give the
    impeller for the gearbox output torque ``t_out_dem``: through the ratio the gearbox is at
    (from its speed sensors; the commanded gear while slow), then through the converter,
    multiplied by its torque ratio while open, one to one when locked up. Returns (gear,
    lock-up wanted, input torque, ratio, lock-up share, turbine torque for the TCU)."""
    pedal = filtered_pedal(cs, x, p, acc, dt)
    gear = scheduled_gear(cs, p, tab, x[L.X_VEHICLE_SPEED], pedal, dt, acc)
    return demand_in_gear(x, p, tab, gear, pedal, t_out_dem)


@kernel
def scu_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller (8 ms): engine torque, gear, lock-up and brake requests."""
    v = x[L.X_VEHICLE_SPEED]
    w = x[L.X_INPUT_SPEED]
    w_t = x[L.X_TURBINE_SPEED]
    k = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    w_out = k * v
    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_out_dem = driver_demand(
        p, tab, acc, brk, v, grade
    )
    filter_demand(cs, p, p_wheel_dem, acc, dt)
    gear, lockup, t_in_dem, g, share_lu, t_turbine = automatic_demand(
        cs, x, acc, p, tab, dt, t_out_dem
    )
    w_acc = w if w > p[L.P_SPEED_REG_ENGINE] else p[L.P_SPEED_REG_ENGINE]
    t_acc = p[L.P_ACCESSORY_MECH_POWER] / w_acc
    t_engine_req = t_in_dem + t_acc

    mode = L.MODE_TRACTION
    fuel_on = 1.0
    if v < 0.1 and acc <= 0.0:
        mode = L.MODE_STANDSTILL
        t_engine_req = 0.0
    elif acc <= 0.0:
        t_engine_req = 0.0
        mode = L.MODE_IDLE
        if v > p[L.P_FUEL_CUT_VEHICLE_SPEED]:
            mode = L.MODE_OVERRUN
            if fuel_cut_allowed(cs, p, w):
                fuel_on = 0.0
    write_requests(
        r,
        t_engine_req,
        0.0,
        t_brake_dem,
        0.0,
        fuel_on,
        1.0,
        p[L.P_IDLE_SPEED],
        p_wheel_dem,
        mode,
    )
    r[L.R_GEAR] = gear
    r[L.R_LOCKUP] = lockup
    r[L.R_TURBINE_TORQUE] = t_turbine
    if p[P_GB_KIND] > 0.5:
        # a launch clutch couples the engine rigidly: the torque it passes includes the
        # engine's inertia torque, so the TCU reads the engine's net torque request instead
        r[L.R_TURBINE_TORQUE] = t_engine_req - t_acc
    r[L.R_OUTPUT_SPEED] = w_out
    r[L.R_ENGINE_SPEED] = w
    r[L.R_INPUT_SPEED] = w_t


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU (with the TCU's torque reduction while upshifting, or an AMT's
    torque interruption) and BCU."""
    t_request = r[L.R_ENGINE_TORQUE]
    fuel_request = r[L.R_FUEL_ON]
    if p[P_GB_KIND] > KIND_AMT - 0.5:
        t_amt = amt_engine_torque(u, x, p, tab, t_request)
        r[L.R_ENGINE_TORQUE] = t_amt
        if t_amt < 0.0:
            r[L.R_FUEL_ON] = 0.0  # the engine is to slow down with the clutch open: fuel cut
    else:
        cut = shift_torque_reduction(u, x, p, tab)
        if cut > 0.0:
            r[L.R_ENGINE_TORQUE] = t_request - cut if t_request > cut else 0.0
    ecu_step(u, r, cs, x, p, tab, dt)
    r[L.R_ENGINE_TORQUE] = t_request
    r[L.R_FUEL_ON] = fuel_request
    bcu_step(u, r, p)


@kernel
def interval_events(x, u, p, tab, aux, work, status):
    """Shift clutches lock (or have their drift re-imposed), the vehicle and the shafts stop
    at rest, and the turbine's kinetic energy is recorded for the audit."""
    shift_events(x, u, p, tab, status)
    vehicle_stop_with_turbine(x, p, tab, u)
    clamp_shaft_at_rest(x, p)


@kernel
def tcu_bus(r, x, p, tab):
    """What the TCU reads over the bus beside a user's commands (the built-in SCU writes the
    same in its step): the torque into the gearbox, the output, engine and input speeds."""
    w = x[L.X_INPUT_SPEED]
    w_t = x[L.X_TURBINE_SPEED]
    t_p, t_tc = converter_torques(p, tab, w, w_t)
    c_lu = x[L.X_CLUTCH]
    t_lu = c_lu * p[P_LOCKUP_CAPACITY] * sat_unit((w - w_t) * p[P_LOCKUP_INV_SLIP])
    r[L.R_TURBINE_TORQUE] = t_tc + t_lu
    if p[P_GB_KIND] > 0.5:
        w_acc = w if w > p[L.P_SPEED_REG_ENGINE] else p[L.P_SPEED_REG_ENGINE]
        r[L.R_TURBINE_TORQUE] = r[L.R_ENGINE_TORQUE] - p[L.P_ACCESSORY_MECH_POWER] / w_acc
    r[L.R_OUTPUT_SPEED] = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS] * x[L.X_VEHICLE_SPEED]
    r[L.R_ENGINE_SPEED] = w
    r[L.R_INPUT_SPEED] = w_t
    r[L.R_ENGINE_ON] = 1.0  # no idle stop: the ECU keeps the engine running


def _sensors(stepped) -> dict[str, float]:
    """The stepped gearbox's sensors at a tick: engine, gear, shift, input shaft, clutch."""
    x, u = stepped.x, stepped.arrays.u
    w = float(x[L.X_INPUT_SPEED])
    return {
        "engine_speed_rad_s": w,
        "engine_full_load_n_m": engine_full_load_n_m(stepped.run.engine_map, w),
        "gear": float(u[L.U_GEAR]),
        "shifting": 1.0 if u[L.U_SHIFT_PHASE] > 0.5 else 0.0,
        "turbine_speed_rad_s": float(x[L.X_TURBINE_SPEED]),
        "lockup_engagement": float(min(x[L.X_CLUTCH], u[L.U_LOCKUP])),
    }


def _limits(p) -> dict[str, tuple[float, float]]:
    return {
        "engine_torque_n_m": ENGINE_TORQUE_RANGE_N_M,
        "gear": (1.0, float(p[P_N_GEARS])),
        "lockup": (0.0, 1.0),
        "brake_torque_n_m": (0.0, float(p[L.P_BRAKE_MAX_TORQUE])),
    }


#: a user's controller commands the engine torque, the gear, the lock-up and the brakes
CONTROL = ControlInterface(
    commands=(
        ("engine_torque_n_m", L.R_ENGINE_TORQUE),
        ("gear", L.R_GEAR),
        ("lockup", L.R_LOCKUP),
        ("brake_torque_n_m", L.R_BRAKE_TORQUE),
        ("fuel_on", L.R_FUEL_ON),
    ),
    required=("engine_torque_n_m", "gear", "brake_torque_n_m"),
    sensors=(
        "engine_speed_rad_s",
        "engine_full_load_n_m",
        "gear",
        "shifting",
        "turbine_speed_rad_s",
        "lockup_engagement",
    ),
    defaults=(("lockup", 0.0), ("fuel_on", 1.0)),
    limits=_limits,
    read=_sensors,
    bus=tcu_bus,
    integers=("gear",),
)


def _bindings(vehicle):
    return "conventional_at", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": scu_step,
        "transmission_step": tcu_step,
        "local_step": local_step,
        "interval_events": interval_events,
    }


@lru_cache(maxsize=16)
def wheel_torque_envelope_n_m(engine, launch, gearbox, wheel_radius_m, machine=None):
    """Most wheel torque [N m] at each speed of :data:`ENVELOPE_SPEED_GRID_M_S`: the best
    gear at full load, below its launch speed the converter multiplying (``launch`` a
    :class:`TorqueConverterParams`) or the launch clutch slipping at the full-load launch
    speed (a :class:`LaunchClutchParams`): what the full accelerator asks for. With an
    electric ``machine`` on the impeller side (a P2 hybrid), its motoring envelope adds to
    the engine's full load."""
    engine_map = maps.engine_map(engine)
    w_grid = engine_map.speed_grid_rad_s
    t_full = engine_map.full_load_torque_n_m
    if machine is not None:
        machine_map = maps.isa_map(machine)
        t_full = t_full + np.interp(
            w_grid, machine_map.speed_grid_rad_s, machine_map.max_torque_motoring_n_m
        )
    w_max = engine.max_speed_rpm * RAD_S_PER_RPM
    if isinstance(launch, LaunchClutchParams):
        curves = None
        w_stall = launch.launch_speed_full_rpm * RAD_S_PER_RPM
    else:
        # stall: the speed where the converter absorbs the full-load torque at SR = 0
        curves = converter_curves(launch)
        absorbed = curves.capacity_n_m_s2[0] * w_grid**2
        w_stall = float(np.interp(0.0, absorbed - t_full, w_grid))
    k = gearbox.final_drive_ratio / wheel_radius_m
    best = np.zeros_like(ENVELOPE_SPEED_GRID_M_S)
    for ratio, eta in zip(gearbox.gear_ratios, gearbox.gear_efficiencies, strict=True):
        w_t = ratio * k * ENVELOPE_SPEED_GRID_M_S
        w_e = np.maximum(w_t, w_stall)
        t_e = np.interp(w_e, w_grid, t_full)
        sr = np.minimum(w_t / w_e, 1.0)
        tr = 1.0
        if curves is not None:
            tr = np.maximum(np.interp(sr, curves.speed_ratio, curves.torque_ratio), 1.0)
        t_wheel = np.where(
            w_t <= w_max,
            gearbox.final_drive_ratio * gearbox.final_drive_efficiency * ratio * eta * tr * t_e,
            0.0,
        )
        best = np.maximum(best, t_wheel)
    if curves is not None and converter_torques_n_m(curves, launch, w_stall, 0.0)[0] <= 0.0:
        raise ValueError("converter absorbs no torque at stall")
    return best


def launch_element(vehicle):
    """What launches the car: the torque converter (automatic) or the launch clutch."""
    return vehicle.torque_converter if vehicle.gearbox.is_automatic else vehicle.launch_clutch


def pack_converter_of(vehicle, packing) -> None:
    """The torque converter and its lock-up clutch, or a DCT's or AMT's launch clutch."""
    if not vehicle.gearbox.is_automatic:
        peak_n_m = float(np.max(packing.maps["engine_map"].full_load_torque_n_m))
        pack_launch_clutch(vehicle.launch_clutch, peak_n_m, packing.p, packing.tables)
        return
    curves = converter_curves(vehicle.torque_converter)
    packing.maps["converter_curves"] = curves
    pack_converter(vehicle.torque_converter, curves, packing.p, packing.tables)


def pack_gearbox_of(vehicle, packing) -> None:
    """The gearbox and final drive; the translating mass with the wheels and the gearbox
    output reflected (the turbine is a body of its own)."""
    gb = vehicle.gearbox
    pack_gearbox(gb, vehicle.rates.tcu_period_s, packing.p, packing.tables)
    packing.p[L.P_EQUIVALENT_MASS] = equivalent_mass_kg(
        vehicle.body, gb.output_inertia_kg_m2, gb.final_drive_ratio, mass_kg=vehicle.test_mass_kg
    )


def pack_body_of(vehicle, packing) -> None:
    """The body and its road load."""
    pack_body(vehicle.body, vehicle.test_mass_kg, packing.p)


def pack_supervisor_of(vehicle, packing) -> None:
    """Braking, fuel cut and idle control, the wheel-torque envelope, the shift schedule and
    the lock-up schedule."""
    sup = vehicle.supervisor
    sched = vehicle.shift_schedule
    p = packing.p
    pack_brakes_fuel_cut_idle(sup, p)
    p[L.P_POWER_FILTER_TAU] = 0.5  # the filtered power is not read by this strategy
    p[P_MIN_TIME_IN_GEAR] = sched.min_time_in_gear_s
    p[P_PEDAL_FILTER_TAU] = sched.pedal_filter_s
    p[P_LOCKUP_MIN_GEAR] = sched.lockup_min_gear
    p[P_LOCKUP_MIN_SPEED] = sched.lockup_min_speed_km_h / 3.6
    p[P_LOCKUP_MAX_PEDAL] = sched.lockup_max_pedal
    up = np.column_stack([sched.upshift_light_km_h, sched.upshift_full_km_h]) / 3.6
    down = np.column_stack([sched.downshift_light_km_h, sched.downshift_full_km_h]) / 3.6
    packing.tables[L.T_UPSHIFT_SPEED] = up
    packing.tables[L.T_DOWNSHIFT_SPEED] = down
    envelope = wheel_torque_envelope_n_m(
        vehicle.engine, launch_element(vehicle), vehicle.gearbox, vehicle.body.wheel_radius_m
    )
    p[L.P_V_GRID0], p[L.P_V_INV_DV] = grid_descriptor(ENVELOPE_SPEED_GRID_M_S, "AT speed")
    packing.tables[L.T_MAX_WHEEL_TORQUE] = envelope


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    """Engine at idle in first gear with the converter open (or, rolling, in the gear the
    schedule gives at light pedal with the turbine at its speed)."""
    x0 = packing.x0
    p = packing.p
    k = p[L.P_FINAL_DRIVE_RATIO] / vehicle.body.wheel_radius_m
    gear = 1
    for i, v_up in enumerate(vehicle.shift_schedule.upshift_light_km_h):
        if v0_m_s * 3.6 > v_up:
            gear = i + 2
    ratio = vehicle.gearbox.gear_ratios[gear - 1]
    x0[L.X_VEHICLE_SPEED] = v0_m_s
    x0[L.X_TURBINE_SPEED] = ratio * k * v0_m_s
    x0[L.X_INPUT_SPEED] = max(packing.maps["engine_map"].idle_speed_rad_s, x0[L.X_TURBINE_SPEED])
    x0[L.X_E_TURBINE_KINETIC] = 0.5 * p[P_TURBINE_INERTIA] * x0[L.X_TURBINE_SPEED] ** 2
    packing.maps["initial_gear"] = gear
    set_tolerances(packing, ENGINE_STATES, AT_STATES, BODY_STATES)


def _summary(vehicle, packing, x0, x1, status, audit, duration_s):
    """Fuel figures, and the shifts per kilometre (hunting shows here)."""
    s = fuel_summary(packing, x0, x1, status, audit, duration_s)
    distance_km = (x1[L.X_DISTANCE] - x0[L.X_DISTANCE]) / 1000.0
    s["gear_shifts"] = status[L.S_GEAR_SHIFTS]
    s["shifts_per_km"] = status[L.S_GEAR_SHIFTS] / distance_km if distance_km > 0 else 0.0
    return s


ARCHITECTURE = Architecture(
    name="conventional_at",
    description="engine, stepped gearbox: automatic with torque converter, DCT or AMT (issue 14)",
    required_tables=(
        "engine",
        "gearbox",
        "shift_schedule",
        "body",
        "accessory",
        "supervisor",
    ),
    components=(
        pack_engine_of,
        pack_converter_of,
        pack_gearbox_of,
        pack_body_of,
        pack_driver_of,
        pack_supervisor_of,
    ),
    bindings=_bindings,
    initial_state=_initial_state,
    summary=_summary,
    audit_terms=ENGINE_AUDIT + AT_AUDIT + BODY_AUDIT,
    channels=ENGINE_LOG + AT_LOG + ("mode", "wheel_power_demand_w"),
    has_engine=True,
    has_battery=False,
    n_states=L.N_STATES,  # the engine's thermal node is appended last
    optional_tables=("engine_thermal", "torque_converter", "launch_clutch"),
    unused_fields=(
        "supervisor.governor_gain_n_m_per_rad_s",
        "supervisor.engine_speed_rate_up_rpm_s",
        "supervisor.engine_speed_rate_down_rpm_s",
        "supervisor.power_filter_s",
        "supervisor.stratified_torque_margin",
    ),
    control=CONTROL,
)
