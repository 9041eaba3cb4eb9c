"""A series hybrid: a traction motor drives the wheels through a single reduction (as the
battery-electric vehicle), and a generator set — an engine directly coupled to a generator on
one shaft — and a lithium-ion battery share the DC bus with it. The engine never drives the
wheels.

Two mechanical degrees of freedom: the vehicle (the motor's rotor reflected into its
equivalent mass) and the genset shaft (``X_INPUT_SPEED``, engine and generator inertia). The
battery delivers the motor's and the accessory's power less what the generator delivers.

Supervisory controller (ours, 8 ms):

* traction and braking as the battery-electric vehicle: the accelerator asks for its share of
  the motor's wheel-torque envelope; braking regenerates through the motor within its envelope,
  the battery's charge limit (less what the genset is delivering) and a power cap; the
  friction brakes add the rest;
* the genset: its electrical power from an ECMS (``strategy = "ecms"``: fuel power + s x
  battery chemical power, minimised each tick over *off* and the points of the genset's
  best-efficiency line, ``s = s0 + K (SOC_target - SOC)``) or a thermostat power follower
  (``"thermostat"``); on/off with minimum on and off times; the generator cranks the engine to
  its start speed, then holds the line speed of the requested power while the engine gives
  the line torque. See :mod:`hevsim.controllers.series_supervisor`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..components import maps
from ..components.battery_kernels import AUDIT_TERMS as BATTERY_AUDIT
from ..components.battery_kernels import LOG_CHANNELS as BATTERY_LOG
from ..components.battery_kernels import STATES as BATTERY_STATES
from ..components.battery_kernels import battery_power_limits
from ..components.body import road_load_force_n
from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import STATES as BODY_STATES
from ..components.body_kernels import bcu_step, clamp_vehicle_at_rest
from ..components.engine_kernels import AUDIT_TERMS as ENGINE_AUDIT
from ..components.engine_kernels import LOG_CHANNELS as ENGINE_LOG
from ..components.engine_kernels import STATES as ENGINE_STATES
from ..components.engine_kernels import clamp_shaft_at_rest, ecu_step, engine_warmed
from ..components.genset_kernels import AUDIT_TERMS as GENSET_AUDIT
from ..components.genset_kernels import LOG_CHANNELS as GENSET_LOG
from ..components.genset_kernels import (
    N_GEN_CONTROLLER_STATES,
    N_GEN_PARAMS,
    generator_loss_power,
    generator_mcu_step,
    genset_shaft,
    pack_generator,
)
from ..components.genset_kernels import STATES as GENSET_STATES
from ..components.grids import grid_descriptor
from ..components.isa_kernels import AUDIT_TERMS as MACHINE_AUDIT
from ..components.isa_kernels import LOG_CHANNELS as MACHINE_LOG
from ..components.isa_kernels import STATES as MACHINE_STATES
from ..components.isa_kernels import machine_loss_power, mcu_step_on_bus
from ..controllers.driver_kernels import driver_step
from ..controllers.genset_line import build_genset_line
from ..controllers.supervisor_kernels import (
    driver_demand,
    equivalence_factor,
    rate_limited_target,
    write_requests,
)
from ..controllers.tables import uniform_interp2
from ..core import layout as L
from ..core.interp import clip, lookup1
from ..core.jit import inline_kernel, kernel
from ..core.table_cache import disk_cached
from ..units import J_PER_KWH, RAD_S_PER_RPM
from . import hybrid_control as hc
from .base import Architecture, ControlInterface, set_tolerances
from .bev import (
    electric_drive,
    no_transmission_step,
    pack_battery_of,
    pack_body_of,
    pack_braking,
    pack_driver_of,
    pack_machine_of,
    pack_reduction_of,
    regen_blend,
)
from .fuel import battery_summary, fuel_summary
from .ivt_driveline import pack_engine_of

#: the architecture's own parameter slots, after the generator's
P_REGEN_MAX_POWER = L.P_ARCH + N_GEN_PARAMS + 0  # most power regenerated at the wheels [W]
P_GS_INV_DP = L.P_ARCH + N_GEN_PARAMS + 1  # genset line: inverse power spacing [1/W] (from 0)
P_GS_N = L.P_ARCH + N_GEN_PARAMS + 2  # genset line: number of power points
P_GS_MAX_POWER = L.P_ARCH + N_GEN_PARAMS + 3  # genset line: highest power [W]
P_GS_MIN_ON = L.P_ARCH + N_GEN_PARAMS + 4  # [s]
P_GS_MIN_OFF = L.P_ARCH + N_GEN_PARAMS + 5  # [s]
P_GS_SOC_LOW = L.P_ARCH + N_GEN_PARAMS + 6  # start below [-]
P_GS_SOC_HIGH = L.P_ARCH + N_GEN_PARAMS + 7  # thermostat: stop above [-]
P_GS_SOC_FORCE_OFF = L.P_ARCH + N_GEN_PARAMS + 8  # stop above, whatever the timer [-]
P_GS_STRATEGY = L.P_ARCH + N_GEN_PARAMS + 9  # 0 ECMS, 1 thermostat
P_GS_MIN_POWER = L.P_ARCH + N_GEN_PARAMS + 10  # least power while running [W]
P_GS_MIN_SPEED = L.P_ARCH + N_GEN_PARAMS + 11  # cranking target, low end of the line [rad/s]
P_GS_CHARGE_GAIN = L.P_ARCH + N_GEN_PARAMS + 12  # thermostat: W per unit SOC deficit
P_GS_FILTER_TAU = L.P_ARCH + N_GEN_PARAMS + 13  # [s]
P_GS_MAX_SPEED = L.P_ARCH + N_GEN_PARAMS + 14  # top of the line: a speed target's limit [rad/s]
N_SERIES_PARAMS = N_GEN_PARAMS + 15
assert N_SERIES_PARAMS <= L.N_ARCH_PARAMS

#: controller memory, after the generator's
C_GS_STATE = L.C_ARCH + N_GEN_CONTROLLER_STATES + 0  # GENSET_OFF / _CRANKING / _RUNNING
C_GS_TIMER = L.C_ARCH + N_GEN_CONTROLLER_STATES + 1  # time since it started or stopped [s]
C_GS_POWER = L.C_ARCH + N_GEN_CONTROLLER_STATES + 2  # filtered power request [W]
assert C_GS_POWER < L.N_CONTROLLER_STATES

GENSET_OFF = 0.0
GENSET_CRANKING = 1.0
GENSET_RUNNING = 2.0
STRATEGY_CODES = {"ecms": 0.0, "thermostat": 1.0}
#: a running genset does not stop while the bus needs more than this share of the battery's
#: discharge limit (it would be started again at once)
HOLD_ON_SHARE = 0.6


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``.

    The genset shaft (engine + generator) and the electric drive (motor, reduction, vehicle)
    share the battery through the DC bus."""
    p_gen_w, p_acc_mech_w = genset_shaft(x, u, p, tab, dx, aux)
    electric_drive(x, u, p, tab, dx, aux, p_gen_w)
    dx[L.X_E_ACCESSORY] += p_acc_mech_w


@inline_kernel
def generator_power_now(x, p, tab):
    """The generator's electrical power [W] at the present state (negative delivering)."""
    w = x[L.X_INPUT_SPEED]
    w_pos = w if w > 0.0 else 0.0
    t_gen = x[L.X_GEN_TORQUE]
    return t_gen * w + generator_loss_power(p, tab, w_pos, t_gen)


@inline_kernel
def line_fuel(p, tab, p_gen_w):
    """Fuel rate [kg/s] on the genset's best-efficiency line at electrical power ``p_gen_w``."""
    return lookup1(tab, p, L.T_GENSET_FUEL, 0.0, p[P_GS_INV_DP], p_gen_w)


@kernel
def ecms_genset_power(p, tab, s, p_need_w, p_lo_w, p_hi_w, soc):
    """ECMS over the genset's line: the running power [W] of least equivalent cost
    ``fuel LHV + s (P_b + R P_b^2 / Voc^2)`` (``P_b`` the battery's terminal power, the
    quadratic term its resistive loss) within [``p_lo_w``, ``p_hi_w``], and whether it costs
    less than the genset off."""
    ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    r_ohm = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    k_loss = r_ohm / (ocv * ocv)
    lhv = p[L.P_FUEL_LHV]
    n = int(p[P_GS_N])
    dp = p[P_GS_MAX_POWER] / (n - 1)
    lo = p_lo_w if p_lo_w > p[P_GS_MIN_POWER] else p[P_GS_MIN_POWER]
    best_cost = 1e300
    best_p = clip(lo, 0.0, p[P_GS_MAX_POWER])
    for i in range(n):
        p_gen = i * dp
        if p_gen < lo or p_gen > p_hi_w:
            continue
        p_b = p_need_w - p_gen
        cost = line_fuel(p, tab, p_gen) * lhv + s * (p_b + k_loss * p_b * p_b)
        if cost < best_cost:
            best_cost = cost
            best_p = p_gen
    if best_cost == 1e300:  # nothing feasible on the grid: the nearest bound
        p_b = p_need_w - best_p
        best_cost = line_fuel(p, tab, best_p) * lhv + s * (p_b + k_loss * p_b * p_b)
    cost_off = s * (p_need_w + k_loss * p_need_w * p_need_w)
    return best_p, best_cost < cost_off


@kernel
def genset_decision(cs, p, tab, p_need_w, p_lo_w, p_hi_w, soc, running):
    """The strategy's running power [W] and whether it wants the genset on."""
    if p[P_GS_STRATEGY] < 0.5:
        s = equivalence_factor(p, soc)
        cs[L.C_ECMS_S] = s
        p_on, cheaper = ecms_genset_power(p, tab, s, p_need_w, p_lo_w, p_hi_w, soc)
        return p_on, cheaper or soc < p[P_GS_SOC_LOW]
    want = soc < p[P_GS_SOC_LOW] or (running and soc < p[P_GS_SOC_HIGH])
    p_on = p_need_w + p[P_GS_CHARGE_GAIN] * (p[L.P_SOC_TARGET] - soc)
    return clip(p_on, p[P_GS_MIN_POWER], p_hi_w), want


@kernel
def genset_on_off(cs, p, status, want, must_on, hold_on, soc, w_gen, dt):
    """The genset's state machine with minimum on and off times: returns its state.
    ``must_on``: the bus needs more than the battery gives (start now); ``hold_on``: it needs
    a good share of it (do not stop, so it does not stop only to be needed again)."""
    state = cs[C_GS_STATE]
    cs[C_GS_TIMER] += dt
    timer = cs[C_GS_TIMER]
    must_off = soc > p[P_GS_SOC_FORCE_OFF] and not must_on
    if state > 0.5:
        if must_off or (not want and not hold_on and timer >= p[P_GS_MIN_ON]):
            if timer < p[P_GS_MIN_ON]:
                status[L.S_GENSET_SHORT_RUNS] += 1.0
            status[L.S_ENGINE_STOPS] += 1.0
            state = GENSET_OFF
            cs[C_GS_TIMER] = 0.0
    else:
        # the minimum off time counts from a stop, not from the start of the run
        rested = timer >= p[P_GS_MIN_OFF] or status[L.S_ENGINE_STOPS] == 0.0
        if must_on or (want and not must_off and rested):
            if not rested:
                status[L.S_GENSET_FORCED_STARTS] += 1.0
            state = GENSET_CRANKING
            cs[C_GS_TIMER] = 0.0
    if state == GENSET_CRANKING and w_gen >= p[L.P_ENGINE_START_SPEED]:
        state = GENSET_RUNNING
        status[L.S_ENGINE_STARTS] += 1.0
    cs[C_GS_STATE] = state
    return state


@kernel
def series_scu_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller (8 ms): motor and brake torques, and the genset's power, on/off
    and speed target (the module's docstring)."""
    v = x[L.X_VEHICLE_SPEED]
    soc = x[L.X_SOC]
    w_gen = x[L.X_INPUT_SPEED]
    w_m = p[L.P_FINAL_DRIVE_RATIO] * p[L.P_INV_WHEEL_RADIUS] * v
    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_motor = driver_demand(
        p, tab, acc, brk, v, grade
    )
    t_brake = t_brake_dem
    p_dis, p_chg = battery_power_limits(p, tab, soc, x[L.X_BATTERY_TEMP_K])
    p_gen_now = -generator_power_now(x, p, tab)
    mode = L.MODE_STANDSTILL if (v < 0.1 and acc <= 0.0) else L.MODE_TRACTION
    if brk > 0.0 and v > p[L.P_REGEN_MIN_SPEED]:
        # the battery takes what the genset still delivers as well
        p_chg_bus = p_chg - p_gen_now if p_chg > p_gen_now else 0.0
        t_motor, t_brake = regen_blend(
            p, tab, v, t_brake_dem, p_dis + p_gen_now, p_chg_bus, p[P_REGEN_MAX_POWER]
        )
        mode = L.MODE_REGEN
    w_m_pos = w_m if w_m > 0.0 else 0.0
    p_need = t_motor * w_m + machine_loss_power(p, tab, w_m_pos, t_motor)
    p_need += p[L.P_ACCESSORY_ELEC_POWER]
    p_lo = p_need - p_dis
    p_hi = p_need + p_chg
    running = cs[C_GS_STATE] == GENSET_RUNNING
    p_on, want = genset_decision(cs, p, tab, p_need, p_lo, p_hi, soc, running)
    hold_on = p_need > HOLD_ON_SHARE * p_dis
    if not engine_warmed(cs, p, x[L.X_ENGINE_TEMP_K]):
        want = hold_on = True  # the genset runs, and does not stop, until it has warmed up
    state = genset_on_off(cs, p, status, want, p_lo > 0.0, hold_on, soc, w_gen, dt)

    t_engine = 0.0
    fuel_on = 0.0
    engine_on = 0.0
    w_target = 0.0
    if state == GENSET_RUNNING:
        p_cmd = clip(p_on, p[P_GS_MIN_POWER], p[P_GS_MAX_POWER])
        cs[C_GS_POWER] += (p_cmd - cs[C_GS_POWER]) * dt / (p[P_GS_FILTER_TAU] + dt)
        p_req = cs[C_GS_POWER] if cs[C_GS_POWER] > p_lo else clip(p_lo, 0.0, p[P_GS_MAX_POWER])
        w_line = lookup1(tab, p, L.T_GENSET_SPEED, 0.0, p[P_GS_INV_DP], p_req)
        t_engine = lookup1(tab, p, L.T_GENSET_TORQUE, 0.0, p[P_GS_INV_DP], p_req)
        w_target, _ = rate_limited_target(cs, p, w_line, dt)
        fuel_on = 1.0
        engine_on = 1.0
        if mode != L.MODE_REGEN:
            mode = L.MODE_CHARGE
    else:
        cs[C_GS_POWER] = 0.0
        cs[L.C_TARGET_SPEED] = w_gen
        if state == GENSET_CRANKING:
            engine_on = 1.0
            w_target = p[P_GS_MIN_SPEED]
            if mode != L.MODE_REGEN:
                mode = L.MODE_CRANKING
        elif mode == L.MODE_TRACTION:
            mode = L.MODE_ENGINE_OFF
    write_requests(
        r, t_engine, 0.0, t_brake, t_motor, fuel_on, engine_on, w_target, p_wheel_dem, mode
    )


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU, BCU, the generator's MCU (genset speed), and the traction MCU
    within what the battery and the generator give the bus."""
    ecu_step(u, r, cs, x, p, tab, dt)
    bcu_step(u, r, p)
    generator_mcu_step(u, r, cs, x, p, tab, dt)
    w_m = p[L.P_FINAL_DRIVE_RATIO] * p[L.P_INV_WHEEL_RADIUS] * x[L.X_VEHICLE_SPEED]
    mcu_step_on_bus(u, r, cs, x, p, tab, dt, status, w_m, generator_power_now(x, p, tab))


@kernel
def interval_events(x, u, p, tab, aux, work, status):
    """The vehicle and the genset shaft stop at rest."""
    clamp_vehicle_at_rest(x, p, status)
    clamp_shaft_at_rest(x, p)


def _bindings(vehicle):
    return "series", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": series_scu_step,
        "transmission_step": no_transmission_step,
        "local_step": local_step,
        "interval_events": interval_events,
    }


@lru_cache(maxsize=16)
@disk_cached("genset_line")
def genset_line(engine_params, generator_params, min_speed_rpm, max_speed_rpm):
    """The genset's best-efficiency line (cached)."""
    return build_genset_line(
        maps.engine_map(engine_params),
        maps.isa_map(generator_params),
        min_speed_rpm * RAD_S_PER_RPM,
        max_speed_rpm * RAD_S_PER_RPM,
    )


def pack_generator_of(vehicle, packing) -> None:
    """The generator on the genset shaft, with its speed control."""
    gen_map = maps.isa_map(vehicle.generator)
    packing.maps["generator_map"] = gen_map
    sup = vehicle.series_supervisor
    pack_generator(
        vehicle.generator,
        gen_map,
        sup.genset_speed_kp_n_m_per_rad_s,
        sup.genset_speed_ki_n_m_per_rad,
        packing.p,
        packing.tables,
    )


def pack_series_supervisor_of(vehicle, packing) -> None:
    """Braking, regeneration, the genset's line, strategy and on/off settings."""
    sup = vehicle.series_supervisor
    p = packing.p
    pack_braking(sup, p, P_REGEN_MAX_POWER)
    # the ECU only turns the torque request into throttle: the generator holds the speed
    p[L.P_IDLE_KP] = 0.0
    p[L.P_IDLE_KI] = 0.0
    p[L.P_FUEL_RESUME_SPEED] = 0.0
    # cranking: fuel comes on at the engine's idle speed (the genset never idles on the road)
    p[L.P_ENGINE_START_SPEED] = vehicle.engine.idle_speed_rpm * RAD_S_PER_RPM
    p[L.P_TARGET_RATE_UP] = sup.genset_speed_rate_rpm_s * RAD_S_PER_RPM
    p[L.P_TARGET_RATE_DOWN] = sup.genset_speed_rate_rpm_s * RAD_S_PER_RPM
    p[L.P_SOC_TARGET] = sup.soc_target
    p[L.P_ECMS_S0] = sup.ecms_equivalence_factor
    p[L.P_ECMS_KP] = sup.ecms_soc_gain
    p[L.P_ECMS_S_MIN] = sup.ecms_s_min
    p[L.P_ECMS_S_MAX] = sup.ecms_s_max
    p[P_GS_STRATEGY] = STRATEGY_CODES[sup.strategy]
    p[P_GS_MIN_ON] = sup.genset_min_on_s
    p[P_GS_MIN_OFF] = sup.genset_min_off_s
    p[P_GS_SOC_LOW] = sup.soc_low
    p[P_GS_SOC_HIGH] = sup.soc_high
    p[P_GS_SOC_FORCE_OFF] = sup.soc_max_force_off
    p[P_GS_MIN_POWER] = sup.genset_min_power_w
    p[P_GS_MIN_SPEED] = sup.genset_min_speed_rpm * RAD_S_PER_RPM
    p[P_GS_CHARGE_GAIN] = sup.thermostat_charge_gain_w
    p[P_GS_FILTER_TAU] = sup.genset_power_filter_s
    p[P_GS_MAX_SPEED] = sup.genset_max_speed_rpm * RAD_S_PER_RPM
    line = genset_line(
        vehicle.engine, vehicle.generator, sup.genset_min_speed_rpm, sup.genset_max_speed_rpm
    )
    packing.maps["genset_line"] = line
    p0, p[P_GS_INV_DP] = grid_descriptor(line.power_grid_w, "genset power")
    assert p0 == 0.0
    p[P_GS_N] = len(line.power_grid_w)
    p[P_GS_MAX_POWER] = line.max_power_w
    packing.tables[L.T_GENSET_SPEED] = line.speed_rad_s
    packing.tables[L.T_GENSET_TORQUE] = line.engine_torque_n_m
    packing.tables[L.T_GENSET_FUEL] = line.fuel_rate_kg_s


def motor_demand(vehicle, packing, v_m_s, accel_m_s2, grade_rad):
    """Backwards from a speed trace: the traction motor's torque [N m], speed [rad/s] and
    electrical power [W] that follow it (its loss map, the reduction; braking regenerates
    within the motor's envelope, the power cap and above the minimum speed, as
    :func:`regen_blend`; the friction brakes take the rest)."""
    p = packing.p
    motor = packing.maps["isa_map"]
    sup = vehicle.series_supervisor
    r_wheel = vehicle.body.wheel_radius_m
    ratio, eta = vehicle.reduction.ratio, vehicle.reduction.efficiency
    force = p[L.P_EQUIVALENT_MASS] * accel_m_s2 + road_load_force_n(
        vehicle.body, v_m_s, grade_rad, mass_kg=vehicle.test_mass_kg
    )
    t_wheel = force * r_wheel
    w_m = ratio * v_m_s / r_wheel
    t_m = np.where(t_wheel >= 0.0, t_wheel / (ratio * eta), t_wheel / (ratio * (2.0 - eta)))
    t_gen_max = np.interp(w_m, motor.speed_grid_rad_s, motor.max_torque_generating_n_m)
    t_cap = sup.regen_max_power_w / (np.maximum(w_m, 1.0) * (2.0 - eta))  # as regen_blend
    regen_ok = v_m_s > sup.regen_min_vehicle_speed_km_h / 3.6
    t_regen = -np.minimum(-t_m, np.minimum(t_gen_max, t_cap))
    t_m = np.where(t_m < 0.0, np.where(regen_ok, t_regen, 0.0), t_m)
    loss = uniform_interp2(
        motor.loss_power_w, motor.speed_grid_rad_s, motor.torque_grid_n_m, w_m, t_m
    )
    p_motor = np.where((np.abs(t_m) > 0.05) | (w_m > 1.0), t_m * w_m + loss, 0.0)
    return t_m, w_m, p_motor


def backward_fuel_kg(vehicle, cycle, dt_s: float = 0.1) -> dict[str, float]:
    """A backward calculation on the same maps: the DC-bus energy the cycle's speed trace asks
    of the traction motor (:func:`motor_demand`) and the accessory, and the fuel that energy
    costs with the genset always at its best point and a lossless battery — what a
    charge-sustaining forward run's SOC-corrected fuel is checked against (it can only burn
    more). ``hevsim optimal`` gives the tighter bound (battery losses, the line's part load)."""
    packing = ARCHITECTURE.pack(vehicle)
    t = np.arange(0.0, cycle.duration_s, dt_s)
    v = np.interp(t, cycle.time_s, cycle.speed_m_s)
    grade = 0.0 if cycle.grade_rad is None else np.interp(t, cycle.time_s, cycle.grade_rad)
    _, _, p_motor = motor_demand(vehicle, packing, v, np.gradient(v, t), grade)
    bus_j = float(np.sum(p_motor + vehicle.accessory.battery_power_w) * dt_s)
    best = float(packing.maps["genset_line"].efficiency.max())
    return {
        "bus_energy_j": bus_j,
        "best_genset_efficiency": best,
        "fuel_kg": bus_j / (best * packing.maps["engine_map"].fuel_lhv_j_kg),
    }


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    x0 = packing.x0
    x0[L.X_VEHICLE_SPEED] = v0_m_s
    x0[L.X_SOC] = initial_soc
    x0[L.X_INPUT_SPEED] = 0.0  # the genset starts off
    set_tolerances(
        packing, BODY_STATES, ENGINE_STATES, GENSET_STATES, MACHINE_STATES, BATTERY_STATES
    )


def _summary(vehicle, packing, x0, x1, status, audit, duration_s):
    """Fuel economy, SOC, and the genset's starts, running time and mean efficiency."""
    s = fuel_summary(packing, x0, x1, status, audit, duration_s)
    s.update(battery_summary(x0, x1, status, audit))
    delivered_j = float(x1[L.X_E_GEN_ELECTRICAL] - x0[L.X_E_GEN_ELECTRICAL])
    distance_km = (x1[L.X_DISTANCE] - x0[L.X_DISTANCE]) / 1000.0
    s.update(
        {
            "genset_starts": status[L.S_ENGINE_STARTS],
            "genset_starts_per_km": status[L.S_ENGINE_STARTS] / distance_km
            if distance_km > 0
            else 0.0,
            "genset_short_runs": status[L.S_GENSET_SHORT_RUNS],
            "genset_forced_starts": status[L.S_GENSET_FORCED_STARTS],
            "genset_electrical_kwh": delivered_j / J_PER_KWH,
            "genset_mean_efficiency": delivered_j / audit["fuel_j"] if audit["fuel_j"] > 0 else 0.0,
            "regenerated_kwh": audit["regenerated_j"] / J_PER_KWH,
        }
    )
    return s


def _sensors(stepped) -> dict[str, float]:
    """The series hybrid's sensors at a tick: the genset shaft (engine speed), the traction
    motor (its window with the generator's present power on the bus, as its MCU has it) and
    the battery."""
    x, p, tab = stepped.x, stepped.run.p, stepped.run.tab
    w_m = float(p[L.P_FINAL_DRIVE_RATIO] * p[L.P_INV_WHEEL_RADIUS] * x[L.X_VEHICLE_SPEED])
    values = hc.engine_sensors(stepped, float(x[L.X_INPUT_SPEED]))
    battery = hc.battery_sensors(stepped)
    values.update(battery)
    values.update(hc.motor_sensors(stepped, w_m, float(generator_power_now(x, p, tab)), battery))
    return values


def _limits(p) -> dict[str, tuple[float, float]]:
    return hc.common_limits(p) | {"engine_speed_target_rad_s": (0.0, float(p[P_GS_MAX_SPEED]))}


SERIES_COMMANDS = (
    "engine_on",
    "fuel_on",
    "engine_torque_n_m",
    "engine_speed_target_rad_s",
    "motor_torque_n_m",
    "brake_torque_n_m",
)
#: a user's controller commands the genset (on/off, the engine's torque and fuel, the speed
#: the generator holds), the traction motor's torque and the brakes; what its SCU writes
CONTROL = ControlInterface(
    commands=hc.command_slots(*SERIES_COMMANDS),
    # the genset's on/off and fuel have no safe default: all given at every tick
    required=SERIES_COMMANDS,
    sensors=hc.ENGINE_SENSORS + hc.MOTOR_SENSORS + hc.BATTERY_SENSORS,
    defaults=(),
    limits=_limits,
    read=_sensors,
)


ARCHITECTURE = Architecture(
    name="series",
    description="series hybrid: genset (engine + generator), traction motor, reduction, Li-ion",
    required_tables=(
        "engine",
        "generator",
        "motor",
        "reduction",
        "traction_battery",
        "body",
        "accessory",
        "series_supervisor",
    ),
    components=(
        pack_body_of,
        pack_engine_of,
        pack_generator_of,
        pack_machine_of,
        pack_reduction_of,
        pack_battery_of,
        pack_driver_of,
        pack_series_supervisor_of,
    ),
    bindings=_bindings,
    initial_state=_initial_state,
    summary=_summary,
    audit_terms=(("final_drive_loss_j", L.X_E_FINAL_DRIVE_LOSS, "single reduction"),)
    + ENGINE_AUDIT
    + GENSET_AUDIT
    + BODY_AUDIT
    + MACHINE_AUDIT
    + BATTERY_AUDIT,
    channels=ENGINE_LOG + GENSET_LOG + MACHINE_LOG + BATTERY_LOG + ("engine_speed_target_rad_s",),
    has_engine=True,
    has_battery=True,
    optional_tables=("engine_thermal",),
    unused_fields=("rates.tcu_period_s",),  # a single reduction has no TCU
    control=CONTROL,
)
