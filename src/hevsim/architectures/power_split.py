"""A power-split hybrid of the Prius class (issue 14): the engine on the carrier of a planetary
gear set, MG1 on the sun, MG2 and the wheels (through the final drive) on the ring, and a
NiMH or Li-ion battery between the two machines.

The lever (``components.planetary_kernels``) has two degrees of freedom, the engine (carrier)
speed and the vehicle speed; MG1's speed follows from Willis' equation. The engine's torque
lags its throttle, both machines' torques lag their commands, their electrical powers are
``T w + P_loss(w, T)`` from their own maps, and the battery delivers their sum and the
accessory's power.

Supervisory controller (ours, 8 ms):

* **Engine on/off and operating point**: an equivalent-consumption minimisation (ECMS)
  tabulated before the run gives, for the filtered wheel power, the vehicle speed and the
  equivalence factor ``s = s0 + K (SOC_target - SOC)``, the engine power (0: electric drive)
  and its speed: the best-efficiency line's, unless another speed in the window MG1's speed
  limit allows costs less with both machines' losses counted (``power_split_tables``). Above
  the electric-drive speed limit (where also MG1 would overspeed with the carrier held) the
  table has no electric drive; below a SOC floor the engine runs. In traction it runs at least
  ``engine_min_on_s`` once started and stays stopped ``engine_min_off_s``; it stops at once
  on braking and after OVERRUN_STOP_S with the accelerator released. The engine is asked no
  more torque than MG1 can react at the sun's present speed, and its speed target stays below
  where MG1's generating power still reacts full load (else it runs away).
* **MG1** (1 kHz) holds the engine at its speed target through the sun: a PI loop on the
  carrier speed with the engine's torque reacted as feed-forward (``T_mg1 = -T_c S/(S+R)`` at
  steady state); it cranks the engine to its start speed.
* **MG2** (1 kHz) gives the rest of the wheel torque: ``(T_ring - T_ring,mg1) / G`` with
  MG1's actual reaction, within its envelope and what the battery allows beside MG1.
* **Braking**: MG2 regenerates as much of the brake demand as its envelope and the battery
  allow (none below a minimum speed); the friction brakes add the rest. With both pedals
  released MG2 drags with a small force (as an engine's overrun would). The engine is fuel-cut.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..components import maps
from ..components.battery_kernels import AUDIT_TERMS as BATTERY_AUDIT
from ..components.battery_kernels import LOG_CHANNELS as BATTERY_LOG
from ..components.battery_kernels import STATES as BATTERY_STATES
from ..components.battery_kernels import battery_flows, battery_power_limits
from ..components.body import equivalent_mass_kg
from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import STATES as BODY_STATES
from ..components.body_kernels import (
    bcu_step,
    body_lags_and_audit,
    brake_force,
    clamp_vehicle_at_rest,
    pack_body,
    road_load_forces,
)
from ..components.engine_kernels import AUDIT_TERMS as ENGINE_AUDIT
from ..components.engine_kernels import LOG_CHANNELS as ENGINE_LOG
from ..components.engine_kernels import STATES as ENGINE_STATES
from ..components.engine_kernels import (
    clamp_shaft_at_rest,
    ecu_step,
    engine_warmed,
    full_load_torque,
    full_load_torque_now,
    motoring_torque,
    shaft_fade,
)
from ..components.grids import grid_descriptor
from ..components.isa_kernels import AUDIT_TERMS as MACHINE_AUDIT
from ..components.isa_kernels import LOG_CHANNELS as MACHINE_LOG
from ..components.isa_kernels import STATES as MACHINE_STATES
from ..components.isa_kernels import (
    isa_limits,
    machine_lag_and_audit,
    machine_loss_power,
    pack_machine,
)
from ..components.planetary import reaction_sun_speed_cap_rad_s
from ..components.planetary_kernels import AUDIT_TERMS as PLANETARY_AUDIT
from ..components.planetary_kernels import LOG_CHANNELS as PLANETARY_LOG
from ..components.planetary_kernels import (
    P_LEVER_A,
    P_LEVER_B,
    P_MESH_EFFICIENCY,
    P_MG1_MAX_SPEED,
    P_MG1_MAX_TORQUE,
    P_MG2_RATIO,
    P_RING_K,
    lever_dynamics,
    mg1_envelope,
    mg1_lag_and_audit,
    mg1_loss_power,
    mg1_torque_window,
    pack_planetary,
    record_sun_kinetic_energy,
    sun_speed,
)
from ..components.planetary_kernels import STATES as PLANETARY_STATES
from ..controllers.driver_kernels import driver_step
from ..controllers.power_split_tables import build_power_split_tables
from ..controllers.supervisor_kernels import (
    driver_demand,
    ecms_factor_index,
    ecms_lookup,
    filter_demand,
    rate_limited_target,
    write_requests,
)
from ..controllers.tables import pack_ecms_tables
from ..core import layout as L
from ..core.ambient import accessory_elec_power_w
from ..core.interp import clip, lookup1
from ..core.jit import inline_kernel, kernel
from ..core.table_cache import disk_cached
from ..units import RAD_S_PER_RPM
from . import hybrid_control as hc
from .base import Architecture, ControlInterface, set_tolerances
from .bev import no_transmission_step
from .fuel import battery_summary, fuel_summary
from .ivt_driveline import engine_on_shaft, pack_driver_of, pack_engine_of
from .p1_ivt import pack_battery_of

#: the supervisor's parameter slots (P_ARCH + 0..12 are the lever's)
P_EV_MAX_SPEED = L.P_ARCH + 13  # [m/s]
P_SPEED_KP = L.P_ARCH + 14  # [N m per rad/s] at the carrier
P_SPEED_KI = L.P_ARCH + 15  # [N m per rad]
P_COAST_FORCE = L.P_ARCH + 16  # [N]
P_ENGINE_MIN_ON = L.P_ARCH + 17  # [s]
P_ENGINE_MIN_OFF = L.P_ARCH + 18  # [s]
P_LINE_P0 = L.P_ARCH + 19  # best-efficiency line: engine power grid [W]
P_LINE_INV_DP = L.P_ARCH + 20
P_ENGINE_MAX_SPEED = L.P_ARCH + 21  # [rad/s]
P_ENGINE_MIN_POWER = L.P_ARCH + 22  # smallest fuelled power while the engine must run [W]
P_SUN_SPEED_CAP = L.P_ARCH + 23  # highest sun speed at which MG1 reacts full load [rad/s]

#: controller memory of its own (C_ARCH + i)
C_SPEED_I = L.C_ARCH + 0  # MG1 speed loop integral [N m at the carrier]
C_ENGINE_STATE = L.C_ARCH + 1  # ENGINE_OFF / ENGINE_CRANKING / ENGINE_RUNNING

ENGINE_OFF = 0.0
ENGINE_CRANKING = 1.0
ENGINE_RUNNING = 2.0

#: MG1's speed limit is kept this far inside (the target's margin) [-]
MG1_SPEED_MARGIN = 0.95
#: the engine stops once the accelerator has been released this long (a lift of the foot
#: while cruising does not stop it; braking does at once) [s]
OVERRUN_STOP_S = 1.5
#: share of the battery's discharge power the ECMS plans with; the rest is left to MG2's
#: controller for what the filtered demand and the engine's speed ramp do not foresee
#: (hard accelerations: planning with all of it, US06 leaves the band for 11.1 s, 4.9 km/h at
#: most, against 3.8 s and 4.1 km/h)
TABLE_BATTERY_SHARE = 0.5
#: bound of the speed loop's integral [N m]
SPEED_I_MAX = 60.0


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``.

    Engine on the carrier, MG1 on the sun, MG2 geared to the ring, the ring to the wheels
    through the final drive; the lever's mass matrix couples the carrier and the vehicle.
    """
    w_c, fade_w, t_engine, t_accessory = engine_on_shaft(x, u, p, tab, dx, aux)
    v = x[L.X_VEHICLE_SPEED]
    w_r = p[P_RING_K] * v
    w_s = sun_speed(p, w_c, w_r)
    g = p[P_MG2_RATIO]
    w_m2 = g * w_r
    w_m2_pos = w_m2 if w_m2 > 0.0 else 0.0
    t_mg1 = x[L.X_MG1_TORQUE]
    t_mg2 = x[L.X_ISA_TORQUE]
    p_mg1_loss = mg1_loss_power(p, tab, w_s, t_mg1)
    p_mg2_loss = machine_loss_power(p, tab, w_m2_pos, t_mg2)
    p_mg1_w = t_mg1 * w_s + p_mg1_loss
    p_mg2_w = t_mg2 * w_m2 + p_mg2_loss
    p_batt_w = p_mg1_w + p_mg2_w + accessory_elec_power_w(p, u)
    current_a, v_term = battery_flows(x, u, p, tab, dx, p_batt_w)
    # mesh loss on the carrier torque; final-drive loss on the ring's external torque
    t_mesh = (1.0 - p[P_MESH_EFFICIENCY]) * abs(t_engine) * fade_w
    t_ring_ext = g * t_mg2 - p[P_LEVER_B] * t_mg1
    t_fd = (1.0 - p[L.P_FINAL_DRIVE_EFFICIENCY]) * abs(t_ring_ext)
    f_roll, f_aero, f_grade = road_load_forces(
        p, v, u[L.U_GRADE_SIN], u[L.U_GRADE_COS], u[L.U_AIR_DENSITY_RATIO]
    )
    f_brake = brake_force(p, x, v)
    f_res = f_roll + f_aero + f_grade + f_brake
    lever_dynamics(x, p, dx, t_engine - t_mesh - t_accessory, t_mg1, g * t_mg2 - t_fd, f_res)
    machine_lag_and_audit(x, u, p, dx, w_m2, t_mg2, p_mg2_w, p_mg2_loss)
    mg1_lag_and_audit(x, u, p, dx, t_mg1, p_mg1_loss)
    body_lags_and_audit(x, u, p, dx, v, f_roll, f_aero, f_grade, f_brake)
    dx[L.X_E_PLANETARY_LOSS] = t_mesh * w_c
    dx[L.X_E_FINAL_DRIVE_LOSS] = t_fd * w_r
    dx[L.X_E_ACCESSORY] = t_accessory * w_c + accessory_elec_power_w(p, u)
    aux[L.A_MG1_SPEED] = w_s
    aux[L.A_MG2_SPEED] = w_m2
    aux[L.A_MG1_ELEC_POWER] = p_mg1_w
    aux[L.A_ISA_ELEC_POWER] = p_mg2_w
    aux[L.A_BATTERY_POWER] = p_batt_w
    aux[L.A_BATTERY_CURRENT] = current_a
    aux[L.A_BATTERY_VOLTAGE] = v_term
    aux[L.A_RESISTANCE_FORCE] = f_res


@inline_kernel
def ecms_engine_power(cs, p, tab, p_f, v, soc):
    """The tabulated ECMS choice: engine power [W] (0: electric drive) and speed [rad/s]."""
    s_index = ecms_factor_index(cs, p, soc)
    p_e = ecms_lookup(tab, p, L.T_SPLIT_ENGINE_POWER, s_index, p_f, v)
    w_e = ecms_lookup(tab, p, L.T_SPLIT_ENGINE_SPEED, s_index, p_f, v)
    return p_e, w_e


@kernel
def scu_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller (8 ms): engine state and operating point, ring torque for the
    machines, friction brakes (see the module docstring)."""
    v = x[L.X_VEHICLE_SPEED]
    w_e = x[L.X_INPUT_SPEED]
    soc = x[L.X_SOC]
    a = p[P_LEVER_A]
    b = p[P_LEVER_B]
    g = p[P_MG2_RATIO]
    k = p[P_RING_K]
    fd = p[L.P_FINAL_DRIVE_RATIO]
    eta = p[L.P_FINAL_DRIVE_EFFICIENCY]
    w_r = k * v
    idle = p[L.P_IDLE_SPEED]
    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_ring_dem = driver_demand(
        p, tab, acc, brk, v, grade
    )
    filter_demand(cs, p, p_wheel_dem, acc, dt)
    # the carrier speeds MG1's speed limit allows at this ring speed; upwards also where MG1's
    # generating power still reacts the engine's full load (beyond it the engine runs away)
    w_s_max = MG1_SPEED_MARGIN * p[P_MG1_MAX_SPEED]
    w_lo = (b * w_r - w_s_max) / a
    w_hi = (b * w_r + MG1_SPEED_MARGIN * p[P_SUN_SPEED_CAP]) / a
    if w_hi > p[P_ENGINE_MAX_SPEED]:
        w_hi = p[P_ENGINE_MAX_SPEED]
    # the ECMS reads the filtered demand, or the present one when it is higher (a start is not
    # delayed by the filter; a stop is)
    p_f = cs[L.C_POWER_FILT] if cs[L.C_POWER_FILT] > p_wheel_dem else p_wheel_dem
    if p_f < 0.0 or acc <= 0.0:
        p_f = 0.0
    p_e, w_ecms = ecms_engine_power(cs, p, tab, p_f, v, soc)
    if acc <= 0.0 and soc >= p[L.P_SOC_LOW]:
        p_e = 0.0
    # below the idle-stop SOC, or until the engine has warmed up once, it must run
    must_run = soc < p[L.P_SOC_LOW] or not engine_warmed(cs, p, x[L.X_ENGINE_TEMP_K])
    traction = acc > 0.0 and brk <= 0.0
    want_fuel = (p_e > 1.0 and traction) or must_run

    # --- engine state: started when the ECMS (or a low SOC) asks, stopped at once on
    # overrun and braking, but run at least engine_min_on_s in traction and kept stopped
    # engine_min_off_s (no start-stop chatter)
    state = cs[C_ENGINE_STATE]
    cs[L.C_ENGINE_TIMER] += dt
    timer = cs[L.C_ENGINE_TIMER]
    if state == ENGINE_OFF:
        if want_fuel and (timer > p[P_ENGINE_MIN_OFF] or must_run):
            state = ENGINE_CRANKING
            cs[L.C_ENGINE_TIMER] = 0.0
            cs[C_SPEED_I] = 0.0
    elif state == ENGINE_CRANKING:
        if w_e >= p[L.P_ENGINE_START_SPEED]:
            state = ENGINE_RUNNING
            cs[L.C_ENGINE_TIMER] = 0.0
            cs[L.C_TARGET_SPEED] = w_e
            status[L.S_ENGINE_STARTS] += 1.0
    elif not must_run and (
        brk > 0.0
        or cs[L.C_OVERRUN_TIMER] > OVERRUN_STOP_S
        or (traction and p_e <= 1.0 and timer > p[P_ENGINE_MIN_ON])
    ):
        state = ENGINE_OFF
        cs[L.C_ENGINE_TIMER] = 0.0
        status[L.S_ENGINE_STOPS] += 1.0
    cs[C_ENGINE_STATE] = state

    fuel_on = 0.0
    t_engine_req = 0.0
    mode = L.MODE_ENGINE_OFF
    if state == ENGINE_CRANKING:
        w_target = p[L.P_ENGINE_START_SPEED] * 1.05
        mode = L.MODE_CRANKING
    elif state == ENGINE_RUNNING:
        w_line = w_ecms
        if p_e <= 1.0:  # the ECMS would stop it, but it must run (min-on time, low SOC)
            p_e = p[P_ENGINE_MIN_POWER]
            w_line = lookup1(tab, p, L.T_SPLIT_LINE_SPEED, p[P_LINE_P0], p[P_LINE_INV_DP], p_e)
        w_line = clip(w_line, w_lo if w_lo > idle else idle, w_hi)
        w_target, _ = rate_limited_target(cs, p, w_line, dt)
        w_now = w_e if w_e > idle else idle
        # no more torque than MG1 can react at the sun's present speed
        t_mot, t_gen = mg1_envelope(p, tab, a * w_e - b * w_r)
        t_react = a * (t_gen if a * w_e >= b * w_r else t_mot) / p[P_MESH_EFFICIENCY]
        t_max = full_load_torque(p, tab, w_now)
        t_engine_req = clip(p_e / w_now, 0.0, t_max if t_max < t_react else t_react)
        fuel_on = 1.0
        mode = L.MODE_CHARGE if p_e * eta > p_wheel_dem + 500.0 else L.MODE_TRACTION
    else:
        # stopped: the carrier held at rest by the one-way clutch, or spun unfuelled at the
        # floor MG1's speed limit sets at this vehicle speed
        w_target = w_lo * 1.02 if w_lo > 0.0 else 0.0
        if acc > 0.0:
            mode = L.MODE_ASSIST  # electric drive

    # --- ring torque for the machines, and the friction brakes
    t_ring = 0.0
    t_brake = t_brake_dem
    regen_ok = v > p[L.P_REGEN_MIN_SPEED]
    if acc > 0.0:
        t_ring = t_ring_dem
    elif regen_ok:
        p_dis, p_chg = battery_power_limits(p, tab, soc, x[L.X_BATTERY_TEMP_K])
        t_lo, _ = isa_limits(p, tab, g * w_r, p_dis, p_chg)
        back = fd * (2.0 - eta) * g  # wheel torque per MG2 torque, power flowing back
        t_need = -(t_brake_dem + p[P_COAST_FORCE] * p[L.P_WHEEL_RADIUS]) / back
        t_mg2 = clip(t_need, t_lo, 0.0)
        t_ring = g * t_mg2
        if brk > 0.0:
            t_brake = t_brake_dem + back * t_mg2 + p[P_COAST_FORCE] * p[L.P_WHEEL_RADIUS]
            if t_brake < 0.0:
                t_brake = 0.0
            mode = L.MODE_REGEN
    write_requests(
        r, t_engine_req, 0.0, t_brake, 0.0, fuel_on, fuel_on, w_target, p_wheel_dem, mode
    )
    r[L.R_RING_TORQUE] = t_ring
    if v < 0.1 and acc <= 0.0 and state == ENGINE_OFF:
        r[L.R_MODE] = L.MODE_STANDSTILL


@inline_kernel
def machines_step(u, r, cs, x, p, tab, dt, status):
    """MG1's speed loop on the carrier and MG2's torque for the ring (1 kHz)."""
    a = p[P_LEVER_A]
    b = p[P_LEVER_B]
    g = p[P_MG2_RATIO]
    w_c = x[L.X_INPUT_SPEED]
    w_r = p[P_RING_K] * x[L.X_VEHICLE_SPEED]
    w_s = sun_speed(p, w_c, w_r)
    w_pos = w_c if w_c > 0.0 else 0.0
    # the engine's torque as the ECU knows it, reacted through the lever (feed-forward)
    if u[L.U_FUEL_ON] > 0.5:
        t_e = clip(x[L.X_THROTTLE], 0.0, 1.0) * full_load_torque_now(p, u, tab, w_pos)
    else:
        t_e = motoring_torque(p, tab, w_pos) * shaft_fade(p, w_c)
    w_target = r[L.R_TARGET_SPEED]
    err = w_target - w_c
    if w_target <= 0.0 and w_c <= 1.0:
        err = 0.0  # held by the one-way clutch
        cs[C_SPEED_I] = 0.0
    i_new = clip(cs[C_SPEED_I] + p[P_SPEED_KI] * err * dt, -SPEED_I_MAX, SPEED_I_MAX)
    t_mg1 = (p[P_SPEED_KP] * err + i_new - p[P_MESH_EFFICIENCY] * t_e) / a
    t_min, t_max = mg1_torque_window(p, tab, w_s)
    if t_mg1 > t_max or t_mg1 < t_min:
        t_mg1 = clip(t_mg1, t_min, t_max)
        status[L.S_MG1_LIMITED] += 1.0
    else:
        cs[C_SPEED_I] = i_new  # integrate only when not saturated (anti-windup)
    u[L.U_MG1_TORQUE] = t_mg1
    # MG2: the ring torque wanted less MG1's present reaction, within the battery beside MG1
    t_mg1_now = x[L.X_MG1_TORQUE]
    t_mg2 = (r[L.R_RING_TORQUE] + b * t_mg1_now) / g
    w_m2 = g * w_r
    w_m2_pos = w_m2 if w_m2 > 0.0 else 0.0
    p_dis, p_chg = battery_power_limits(p, tab, x[L.X_SOC], x[L.X_BATTERY_TEMP_K])
    p_mg1 = t_mg1_now * w_s + mg1_loss_power(p, tab, w_s, t_mg1_now)
    t_lo, t_hi = isa_limits(p, tab, w_m2_pos, p_dis - p_mg1, p_chg + p_mg1)
    if t_mg2 > t_hi or t_mg2 < t_lo:
        t_mg2 = clip(t_mg2, t_lo, t_hi)
        status[L.S_ISA_LIMITED] += 1.0
    u[L.U_ISA_TORQUE] = t_mg2


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU, BCU, and both machines' controllers."""
    ecu_step(u, r, cs, x, p, tab, dt)
    bcu_step(u, r, p)
    machines_step(u, r, cs, x, p, tab, dt, status)


@kernel
def interval_events(x, u, p, tab, aux, work, status):
    """The vehicle and the carrier stop at rest; the sun's kinetic energy for the audit."""
    clamp_vehicle_at_rest(x, p, status)
    clamp_shaft_at_rest(x, p)
    record_sun_kinetic_energy(x, p)


def _bindings(vehicle):
    return "power_split", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": scu_step,
        "transmission_step": no_transmission_step,
        "local_step": local_step,
        "interval_events": interval_events,
    }


@lru_cache(maxsize=16)
@disk_cached("power_split_tables")
def strategy_tables(engine, mg1, mg2, planetary, battery, wheel_radius_m, accessory_w, sup):
    """The strategy's tables (cached), with the battery's power limits at the SOC target."""
    p_dis, p_chg = _battery_limits(maps.battery_tables(battery), sup.soc_target)
    return build_power_split_tables(
        maps.engine_map(engine),
        maps.isa_map(mg1),
        maps.isa_map(mg2),
        planetary,
        wheel_radius_m=wheel_radius_m,
        battery_discharge_w=TABLE_BATTERY_SHARE * p_dis,
        battery_charge_w=p_chg,
        accessory_w=accessory_w,
        ev_max_speed_m_s=sup.ev_max_speed_km_h / 3.6,
        full_pedal_discharge_w=p_dis,
    )


def _battery_limits(tables_b, soc):
    from ..components.battery import max_charge_power_w, max_discharge_power_w

    return float(max_discharge_power_w(tables_b, soc)), float(max_charge_power_w(tables_b, soc))


def pack_machines_of(vehicle, packing) -> None:
    """MG1 on the sun (with the lever) and MG2 geared to the ring (in the ISA's slots)."""
    mg1_map = maps.isa_map(vehicle.mg1)
    mg2_map = maps.isa_map(vehicle.mg2)
    packing.maps["mg1_map"] = mg1_map
    packing.maps["isa_map"] = mg2_map
    pack_machine(vehicle.mg2, mg2_map, packing.p, packing.tables, on_input_shaft=False)
    pack_planetary(
        vehicle.planetary,
        vehicle.mg1,
        mg1_map,
        packing.p,
        packing.tables,
        vehicle.body.wheel_radius_m,
    )


def pack_body_of(vehicle, packing) -> None:
    """The body; the translating mass with the wheels, the differential, the ring and MG2's
    rotor reflected (the sun and MG1 are in the lever's mass matrix)."""
    pg = vehicle.planetary
    p = packing.p
    pack_body(vehicle.body, vehicle.test_mass_kg, p)
    p[L.P_FINAL_DRIVE_RATIO] = pg.final_drive_ratio
    p[L.P_FINAL_DRIVE_EFFICIENCY] = pg.final_drive_efficiency
    r_wheel = vehicle.body.wheel_radius_m
    ring_inertia = pg.ring_inertia_kg_m2 + vehicle.mg2.inertia_kg_m2 * pg.mg2_reduction_ratio**2
    p[L.P_EQUIVALENT_MASS] = (
        equivalent_mass_kg(
            vehicle.body, ring_inertia, pg.final_drive_ratio, mass_kg=vehicle.test_mass_kg
        )
        + pg.output_inertia_kg_m2 / r_wheel**2
    )


def pack_supervisor_of(vehicle, packing) -> None:
    """The strategy's settings and tables."""
    sup = vehicle.split_supervisor
    p = packing.p
    engine_map = packing.maps["engine_map"]
    tables = strategy_tables(
        vehicle.engine,
        vehicle.mg1,
        vehicle.mg2,
        vehicle.planetary,
        vehicle.battery,
        vehicle.body.wheel_radius_m,
        vehicle.accessory.battery_power_w,
        sup,
    )
    packing.maps["split_tables"] = tables
    p[L.P_SOC_TARGET] = sup.soc_target
    p[L.P_SOC_LOW] = sup.soc_engine_on
    p[L.P_ECMS_S0] = sup.ecms_equivalence_factor
    p[L.P_ECMS_KP] = sup.ecms_soc_gain
    p[L.P_ENGINE_START_SPEED] = sup.engine_start_speed_rpm * RAD_S_PER_RPM
    p[L.P_REGEN_MIN_SPEED] = sup.regen_min_vehicle_speed_km_h / 3.6
    p[L.P_BRAKE_MAX_TORQUE] = sup.max_brake_torque_n_m
    p[L.P_TARGET_RATE_UP] = sup.engine_speed_rate_up_rpm_s * RAD_S_PER_RPM
    p[L.P_TARGET_RATE_DOWN] = sup.engine_speed_rate_down_rpm_s * RAD_S_PER_RPM
    p[L.P_POWER_FILTER_TAU] = sup.power_filter_s
    # MG1 holds the engine's speed: the ECU's idle control and fuel resume are not used
    p[L.P_IDLE_KP] = 0.0
    p[L.P_IDLE_KI] = 0.0
    p[L.P_FUEL_RESUME_SPEED] = 0.0
    p[P_EV_MAX_SPEED] = sup.ev_max_speed_km_h / 3.6
    p[P_SPEED_KP] = sup.speed_kp_n_m_per_rad_s
    p[P_SPEED_KI] = sup.speed_ki_n_m_per_rad
    p[P_COAST_FORCE] = sup.coast_regen_force_n
    p[P_ENGINE_MIN_ON] = sup.engine_min_on_s
    p[P_ENGINE_MIN_OFF] = sup.engine_min_off_s
    p[P_ENGINE_MAX_SPEED] = engine_map.max_speed_rad_s
    p[P_ENGINE_MIN_POWER] = tables.engine_min_power_w
    pg = vehicle.planetary
    p[P_SUN_SPEED_CAP] = reaction_sun_speed_cap_rad_s(
        vehicle.mg1.max_speed_rpm * RAD_S_PER_RPM,
        vehicle.mg1.max_power_generating_w,
        float(np.max(engine_map.full_load_torque_n_m)),
        pg.mesh_efficiency,
        pg.sun_teeth,
        pg.ring_teeth,
    )
    p[P_LINE_P0], p[P_LINE_INV_DP] = grid_descriptor(tables.line_power_grid_w, "line power")
    packing.tables[L.T_SPLIT_LINE_SPEED] = tables.line_speed_rad_s
    p[L.P_V_GRID0], p[L.P_V_INV_DV] = grid_descriptor(tables.speed_grid_m_s, "split speed")
    packing.tables[L.T_MAX_WHEEL_TORQUE] = tables.max_wheel_torque_n_m
    pack_ecms_tables(
        p,
        packing.tables,
        tables.s_grid,
        tables.wheel_power_grid_w,
        tables.speed_grid_m_s,
        {
            L.T_SPLIT_ENGINE_POWER: tables.engine_power_w,
            L.T_SPLIT_ENGINE_SPEED: tables.engine_speed_rad_s,
        },
    )


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    """Engine stopped (the carrier at rest), the vehicle at the cycle's first speed."""
    x0 = packing.x0
    p = packing.p
    x0[L.X_VEHICLE_SPEED] = v0_m_s
    x0[L.X_SOC] = initial_soc
    w_s = -p[P_LEVER_B] * p[P_RING_K] * v0_m_s
    x0[L.X_E_MG1_KINETIC] = 0.5 * p[L.P_ARCH + 3] * w_s**2
    set_tolerances(
        packing, ENGINE_STATES, BODY_STATES, MACHINE_STATES, PLANETARY_STATES, BATTERY_STATES
    )
    packing.atol[L.X_INPUT_SPEED] = 0.05


def _summary(vehicle, packing, x0, x1, status, audit, duration_s):
    """Fuel and SOC figures, engine starts and the machines' limits."""
    s = fuel_summary(packing, x0, x1, status, audit, duration_s)
    s.update(battery_summary(x0, x1, status, audit))
    distance_km = (x1[L.X_DISTANCE] - x0[L.X_DISTANCE]) / 1000.0
    s["engine_starts"] = status[L.S_ENGINE_STARTS]
    s["engine_stops"] = status[L.S_ENGINE_STOPS]
    s["engine_starts_per_km"] = status[L.S_ENGINE_STARTS] / distance_km if distance_km > 0 else 0.0
    s["mg1_limited_steps"] = status[L.S_MG1_LIMITED]
    s["mg2_limited_steps"] = status[L.S_ISA_LIMITED]
    s["regenerated_kwh"] = audit["regenerated_j"] / 3.6e6
    return s


def _sensors(stepped) -> dict[str, float]:
    """The power-split's sensors at a tick: the engine (carrier), MG1 (sun), MG2 (in the
    motor's sensors, its window with MG1's present power on the battery, as its controller
    has it) and the battery."""
    x, p, tab = stepped.x, stepped.run.p, stepped.run.tab
    w_c = float(x[L.X_INPUT_SPEED])
    w_r = float(p[P_RING_K] * x[L.X_VEHICLE_SPEED])
    w_s = float(sun_speed(p, w_c, w_r))
    t_mg1 = float(x[L.X_MG1_TORQUE])
    p_mg1_w = t_mg1 * w_s + float(mg1_loss_power(p, tab, w_s, t_mg1))
    values = hc.engine_sensors(stepped, w_c)
    battery = hc.battery_sensors(stepped)
    values.update(battery)
    values.update(hc.motor_sensors(stepped, float(p[P_MG2_RATIO]) * w_r, p_mg1_w, battery))
    values["mg1_speed_rad_s"] = w_s
    values["mg1_torque_n_m"] = t_mg1
    return values


def _limits(p) -> dict[str, tuple[float, float]]:
    # the ring torque both machines can give at most: MG2 through its gear, MG1's reaction
    t_ring = float(p[P_MG2_RATIO] * p[L.P_ISA_MAX_TORQUE] + p[P_LEVER_B] * p[P_MG1_MAX_TORQUE])
    limits = hc.common_limits(p)
    del limits["motor_torque_n_m"]
    return limits | {
        "engine_speed_target_rad_s": (0.0, float(p[P_ENGINE_MAX_SPEED])),
        "ring_torque_n_m": (-t_ring, t_ring),
    }


SPLIT_REQUIRED = (
    "engine_torque_n_m",
    "engine_speed_target_rad_s",
    "ring_torque_n_m",
    "brake_torque_n_m",
)
#: a user's controller commands the engine's torque and speed (MG1 holds the speed), the ring
#: torque (MG2 gives it less MG1's reaction) and the brakes; what its SCU writes
CONTROL = ControlInterface(
    commands=hc.command_slots(*SPLIT_REQUIRED, "fuel_on", "engine_on"),
    required=SPLIT_REQUIRED,
    sensors=hc.ENGINE_SENSORS
    + ("mg1_speed_rad_s", "mg1_torque_n_m")
    + hc.MOTOR_SENSORS
    + hc.BATTERY_SENSORS,
    defaults=(("fuel_on", 1.0), ("engine_on", 1.0)),
    limits=_limits,
    read=_sensors,
)


ARCHITECTURE = Architecture(
    name="power_split",
    description="power-split hybrid: engine on the carrier, MG1 on the sun, MG2 on the ring",
    required_tables=(
        "engine",
        "planetary",
        "mg1",
        "mg2",
        "battery",
        "body",
        "accessory",
        "split_supervisor",
    ),
    components=(
        pack_engine_of,
        pack_machines_of,
        pack_body_of,
        pack_battery_of,
        pack_driver_of,
        pack_supervisor_of,
    ),
    bindings=_bindings,
    initial_state=_initial_state,
    summary=_summary,
    audit_terms=ENGINE_AUDIT
    + PLANETARY_AUDIT
    + (
        (
            "final_drive_loss_j",
            L.X_E_FINAL_DRIVE_LOSS,
            "counter gears, MG2 reduction, differential",
        ),
    )
    + BODY_AUDIT
    + MACHINE_AUDIT
    + BATTERY_AUDIT,
    channels=ENGINE_LOG
    + PLANETARY_LOG
    + MACHINE_LOG
    + BATTERY_LOG
    + ("engine_speed_target_rad_s",),
    has_engine=True,
    has_battery=True,
    optional_tables=("engine_thermal",),
    n_states=L.N_STATES,  # the engine's thermal node and the cell temperature are last
    unused_fields=("rates.tcu_period_s",),
    control=CONTROL,
)
