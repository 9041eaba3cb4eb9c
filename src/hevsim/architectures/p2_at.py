"""A P2 parallel hybrid with a stepped automatic: engine - disconnect clutch K0 - electric
machine - torque converter with lock-up - N-speed automatic - final drive (issue 14).

Four bodies: the engine shaft (``X_ENGINE_SPEED``, apart from the rest while K0 is open), the
machine shaft with the converter's impeller (``X_INPUT_SPEED``), the turbine with the gearbox
input (``X_TURBINE_SPEED``) and the vehicle. The automatic, its converter, the TCU and the
shift schedule are :mod:`hevsim.architectures.conventional_at`'s; the machine, its MCU and the
battery are the P1 hybrid's (:mod:`hevsim.components.isa_kernels`,
:mod:`hevsim.components.battery_kernels`); K0 is :mod:`hevsim.components.k0_clutch_kernels`.
The accessory is electrical, on the battery.

SCU (8 ms, ours): an equivalent-consumption minimisation (ECMS) evaluated online over the
architecture's control space at each tick: electric drive (K0 open, engine stopped) against
the engine-machine torque splits of the running engine on the machine shaft's speed, with
``s = s0 + K (SOC_target - SOC)``; hysteresis and least on/off times keep the engine from
chattering. Engine start by the machine through a slipping K0 (fuel on above the start speed,
then K0 locks); engine stop opens K0. Regeneration on braking (the machine first, the friction
brakes for the rest) and on accelerator release (the machine drags as the engine's motoring
friction would); idle stop. Gear choice part of the ECMS above the lock-up speed
(``supervisor.gear_choice = "ecms"``): the gears around the engaged one costed each by its best
mode on the locked converter, with least times in gear and a cost per shift so it does not
hunt; the shift schedule below that speed, or throughout with ``"schedule"``. The TCU runs
the shifts.
"""

from __future__ import annotations

import numpy as np

from ..components.automatic_kernels import AUDIT_TERMS as AT_AUDIT
from ..components.automatic_kernels import LOG_CHANNELS as AT_LOG
from ..components.automatic_kernels import (
    P_INERTIA_PHASE,
    P_N_GEARS,
    P_TORQUE_PHASE,
    automatic_dynamics,
    gear_ratio,
    shift_events,
    shift_torque_reduction,
    tcu_step,
    vehicle_stop_with_turbine,
)
from ..components.battery_kernels import AUDIT_TERMS as BATTERY_AUDIT
from ..components.battery_kernels import LOG_CHANNELS as BATTERY_LOG
from ..components.battery_kernels import STATES as BATTERY_STATES
from ..components.battery_kernels import battery_power_limits, battery_too_cold_to_crank
from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import (
    bcu_step,
    body_lags_and_audit,
    brake_force,
    road_load_forces,
)
from ..components.engine_kernels import AUDIT_TERMS as ENGINE_AUDIT
from ..components.engine_kernels import LOG_CHANNELS as ENGINE_LOG
from ..components.engine_kernels import (
    accessory_torque_now,
    clamp_shaft_at_rest,
    ecu_step_at,
    engine_lag_and_audit,
    engine_torque_and_fuel,
    engine_warmed,
    fuelled_rate,
    full_load_torque,
    motoring_torque,
    shaft_fade,
)
from ..components.grids import grid_descriptor
from ..components.isa_kernels import AUDIT_TERMS as ISA_AUDIT
from ..components.isa_kernels import LOG_CHANNELS as ISA_LOG
from ..components.isa_kernels import STATES as ISA_STATES
from ..components.isa_kernels import (
    isa_limits,
    machine_loss_power,
    machine_on_battery,
    mcu_step,
)
from ..components.k0_clutch_kernels import AUDIT_TERMS as K0_AUDIT
from ..components.k0_clutch_kernels import (
    K0_OPEN,
    P_ENGINE_INERTIA,
    P_K0_CAPACITY,
    P_K0_SHARE,
    P_K0_START_TORQUE,
    k0_events_after,
    k0_lock_candidate,
    k0_slip_torque,
    k0_two_shafts,
    pack_k0,
)
from ..components.k0_clutch_kernels import LOG_CHANNELS as K0_LOG
from ..components.k0_clutch_kernels import STATES as K0_STATES
from ..controllers.driver_kernels import driver_step
from ..controllers.optimal_p2_kernels import gearbox_input_torque
from ..controllers.supervisor_kernels import (
    driver_demand,
    filter_demand,
    write_requests,
)
from ..core import layout as L
from ..core.ambient import accessory_elec_power_w
from ..core.assemble import template
from ..core.interp import clip
from ..core.jit import inline_kernel, kernel
from ..units import RAD_S_PER_RPM
from . import hybrid_control as hc
from .base import Architecture, ControlInterface, set_tolerances
from .conventional_at import (
    C_GEAR_CMD,
    C_LAST_SHIFT_DIR,
    C_TIME_IN_GEAR,
    ENVELOPE_SPEED_GRID_M_S,
    P_LOCKUP_MIN_GEAR,
    P_LOCKUP_MIN_SPEED,
    P_MIN_TIME_IN_GEAR,
    demand_in_gear,
    filtered_pedal,
    pack_converter_of,
    pack_gearbox_of,
    scheduled_gear,
    wheel_torque_envelope_n_m,
)
from .conventional_at import _initial_state as at_initial_state
from .conventional_at import _limits as at_limits
from .conventional_at import _sensors as at_sensors
from .conventional_at import pack_body_of as at_pack_body_of
from .conventional_at import pack_supervisor_of as at_pack_supervisor_of
from .conventional_at import tcu_bus as at_tcu_bus
from .fuel import battery_summary, fuel_summary
from .ivt_driveline import pack_driver_of, pack_engine_of
from .p1_ivt import pack_battery_of, pack_hybrid_settings, pack_isa_of

#: the SCU's own controller memory (after the shift schedule's C_ARCH + 0 .. 3)
C_P2_PHASE = L.C_ARCH + 4  # PHASE_* below
C_P2_FUELLED = L.C_ARCH + 5  # 1 once a cranked engine has been fuelled
C_P2_CRANKED = L.C_ARCH + 6  # 1 when the start began with the engine stopped

#: the SCU's own parameter slots (after K0's, P_ARCH + 26 ..)
P_P2_GEAR_BY_ECMS = L.P_ARCH + 26  # 1: the ECMS chooses the gear, 0: the shift schedule
P_P2_SHAFT_MAX_SPEED = L.P_ARCH + 27  # the lower of the engine's and the machine's top [rad/s]

#: the engine's phases (ON is 0: a run starts with the engine idling and K0 locked)
PHASE_ON = 0.0
PHASE_OFF = 1.0
PHASE_CRANKING = 2.0

#: ECMS: engine torques tried at each tick (full load / N_SPLIT apart)
N_SPLIT = 16
#: the equivalence factor's range [-]
S_MIN = 1.0
S_MAX = 6.0
#: a switch between electric and hybrid drive needs this relative gain in equivalent fuel
ECMS_HYSTERESIS = 0.15
#: the engine runs (stays off) at least this long before it stops (starts) again [s]
ENGINE_MIN_ON_S = 2.0
ENGINE_MIN_OFF_S = 2.0
#: SOC hysteresis of idle stop: the engine that had to run stops this far above [-]
SOC_STOP_MARGIN = 0.02
#: a coast (accelerator released, no brake) this long stops a running engine [s]
ENGINE_COAST_STOP_S = 2.0
#: electric drive uses at most this share of the machine's torque window (reserve to crank)
EV_TORQUE_SHARE = 0.8
#: ... and the engine stops for electric drive only below this share (hysteresis)
EV_STOP_SHARE = 0.6
#: engine torque per rad/s of slip while the fuelled engine runs up to the machine's speed
SYNC_GAIN_N_M_PER_RAD_S = 1.5
#: machine torque per rad/s below idle while it spins the shaft up to crank at rest
SPIN_UP_GAIN_N_M_PER_RAD_S = 2.0
#: ECMS gear choice: gears tried on either side of the one engaged
GEAR_REACH = 2
#: ... a shift's loss [J] (assumed: the inertia phase slips about J w dw = 0.3 kg m2 x 200 rad/s
#: x 30 rad/s at a 15 % ratio step, plus the torque phase and the lock-up's release and
#: re-apply, in which regeneration and the locked drive pause)
GEAR_SHIFT_LOSS_J = 3000.0
#: ... over which a gear's saving must repay that loss [s] (about one least time in gear plus
#: the shift: the demand a tick sees lasts about that long in the cycles' ramps)
GEAR_HORIZON_S = 3.0
#: ... a shift reversing the last one waits this many least times in gear (no hunting)
GEAR_REVERSAL_WAIT = 2.0
#: ... and the saving must exceed this share of the engaged gear's equivalent fuel rate
GEAR_HYSTERESIS = 0.02

#: the shafts count as locked when their speeds differ by less than this [rad/s]
LOCKED_SLIP_RAD_S = 0.5


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``.

    The engine drives its own shaft, joined to the machine shaft by K0; the machine shaft
    drives the converter's impeller; the automatic joins the turbine to the vehicle.
    """
    w_m = x[L.X_INPUT_SPEED]
    w_e = x[L.X_ENGINE_SPEED]
    w_e_pos = w_e if w_e > 0.0 else 0.0
    fade_e = shaft_fade(p, w_e)
    t_engine, fuel_kg_s = engine_torque_and_fuel(x, u, p, tab, w_e_pos, fade_e)
    t_accessory = accessory_torque_now(p, u, w_e_pos, fade_e)
    engine_lag_and_audit(x, u, p, tab, dx, aux, w_e, t_engine, fuel_kg_s)
    t_e_net = t_engine - t_accessory

    t_m = machine_on_battery(x, u, p, tab, dx, aux, w_m)

    v = x[L.X_VEHICLE_SPEED]
    f_roll, f_aero, f_grade = road_load_forces(
        p, v, u[L.U_GRADE_SIN], u[L.U_GRADE_COS], u[L.U_AIR_DENSITY_RATIO]
    )
    f_brake = brake_force(p, x, v)
    f_res = f_roll + f_aero + f_grade + f_brake
    locked = u[L.U_CLUTCH_LOCKED] > 0.5
    t_k0_slip = 0.0 if locked else k0_slip_torque(x, u, p)
    t_shaft = t_m + (t_e_net if locked else t_k0_slip)
    # a locked K0 joins the engine to the impeller's shaft
    inv_j_shaft = p[L.P_INV_INPUT_INERTIA] * (p[P_K0_SHARE] if locked else 1.0)
    t_out, t_in, t_p = automatic_dynamics(x, u, p, tab, dx, aux, t_shaft, f_res, inv_j_shaft)
    t_k0 = k0_two_shafts(x, u, p, dx, t_e_net, t_k0_slip)
    body_lags_and_audit(x, u, p, dx, v, f_roll, f_aero, f_grade, f_brake)
    dx[L.X_E_ACCESSORY] = t_accessory * w_e + accessory_elec_power_w(p, u)
    aux[L.A_ENGINE_TORQUE] = t_engine
    aux[L.A_FUEL_RATE] = fuel_kg_s
    aux[L.A_CLUTCH_TORQUE] = t_out
    aux[L.A_RESISTANCE_FORCE] = f_res
    aux[L.A_K0_TORQUE] = t_k0


@inline_kernel
def electric_cost(p, tab, w, t_m, s_factor):
    """Equivalent fuel rate [kg/s] of machine torque ``t_m`` at speed ``w``: its electrical
    power weighted by ``s`` over the fuel's heating value."""
    return s_factor * (t_m * w + machine_loss_power(p, tab, w, t_m)) / p[L.P_FUEL_LHV]


@kernel
def ecms_best_split(p, tab, w, t_need, t_m_min, t_m_max, s_factor):
    """The engine torque [N m] of least equivalent fuel that, with the machine, delivers
    ``t_need`` [N m] on the joined shaft at ``w`` [rad/s], and that cost [kg/s] (inf when no
    split within the machine's window meets it: the engine then gives its full load)."""
    full = full_load_torque(p, tab, w)
    best_t = full
    best_cost = np.inf
    for i in range(N_SPLIT + 1):
        t_e = full * i / N_SPLIT
        t_m = t_need - t_e
        if t_m < t_m_min or t_m > t_m_max:
            continue
        cost = fuelled_rate(p, tab, w, t_e) + electric_cost(p, tab, w, t_m, s_factor)
        if cost < best_cost:
            best_cost = cost
            best_t = t_e
    return best_t, best_cost


@kernel
def gear_cost(p, tab, gear, w_out, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis, p_chg,
              ev_allowed, hybrid_allowed):  # fmt: skip
    """Equivalent fuel rate [kg/s] of ``gear`` at gearbox output speed ``w_out`` [rad/s], the
    converter locked: traction (``acc > 0``) by the cheaper of electric drive and the best
    engine-machine split that the engine's phase allows; braking by the machine's
    regeneration (negative); a coast costs nothing in any gear. NaN when the shaft would turn
    below idle or above the engine's or the machine's top speed; inf when no allowed mode
    meets the demand."""
    w = gear_ratio(p, tab, gear) * w_out
    if w < p[L.P_IDLE_SPEED] or w > p[P_P2_SHAFT_MAX_SPEED]:
        return np.nan
    t_m_min, t_m_max = isa_limits(p, tab, w, p_dis, p_chg)
    if acc > 0.0:
        t_in = gearbox_input_torque(p, tab, gear, w, t_out_dem)
        cost = np.inf
        if ev_allowed and t_in <= EV_TORQUE_SHARE * t_m_max:
            cost = electric_cost(p, tab, w, t_in, s_factor)
        if hybrid_allowed:
            _t_e, cost_hybrid = ecms_best_split(p, tab, w, t_in, t_m_min, t_m_max, s_factor)
            if cost_hybrid < cost:
                cost = cost_hybrid
        return cost
    if brk > 0.0:
        k_regen = gear_ratio(p, tab, gear) * p[L.P_FINAL_DRIVE_RATIO]
        t_m = -t_brake_dem / (k_regen * (2.0 - p[L.P_FINAL_DRIVE_EFFICIENCY]))
        return electric_cost(p, tab, w, t_m if t_m > t_m_min else t_m_min, s_factor)
    return 0.0


@kernel
def cheapest_gear(p, tab, gear, v, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis, p_chg,
                  ev_allowed, hybrid_allowed):  # fmt: skip
    """Over the gears within :data:`GEAR_REACH` of ``gear``, from the least lock-up gear up:
    the cheapest by :func:`gear_cost` and its cost (inf when none meets the demand), the cost
    of ``gear`` itself (NaN outside the speed window), and the lowest gear within the window
    (0 when none is)."""
    w_out = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS] * v
    lo = max(gear - GEAR_REACH, p[P_LOCKUP_MIN_GEAR])
    hi = min(gear + GEAR_REACH, p[P_N_GEARS])
    best = gear
    best_cost = np.inf
    lowest = 0.0
    cost_now = np.nan
    g = lo
    while g <= hi:
        c = gear_cost(p, tab, g, w_out, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis,
                      p_chg, ev_allowed, hybrid_allowed)  # fmt: skip
        if c == c:
            if lowest == 0.0:
                lowest = g
            if c < best_cost:
                best_cost = c
                best = g
        if g == gear:
            cost_now = c
        g += 1.0
    return best, best_cost, cost_now, lowest


@kernel
def ecms_gear(cs, p, tab, v, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis, p_chg,
              ev_allowed, hybrid_allowed, dt):  # fmt: skip
    """The gear the ECMS asks for (:func:`cheapest_gear`), over the modes the engine's phase
    allows now, or over both when those cannot meet the demand in the engaged gear (the
    engine then starts). A shift waits the least time in gear (one reversing the last shift
    :data:`GEAR_REVERSAL_WAIT` of them) and must save, over :data:`GEAR_HORIZON_S`, more than
    its shifts' loss (a reversal's counts the shift it undoes) and :data:`GEAR_HYSTERESIS` of
    the engaged gear's rate; a gear outside the shaft's speed window, or one in which no mode
    meets the demand, is left at once (a kickdown, to the lowest gear tried when none can),
    but the same way as the shift asked last only once that shift has had its torque and
    inertia phases: the TCU runs one shift at a time, and a kickdown chained every tick would
    skip beyond the reach (the driver's pedal answers the shift's torque gap, which is no
    request for more gears)."""
    gear = cs[C_GEAR_CMD]
    cs[C_TIME_IN_GEAR] += dt
    best, best_cost, cost_now, lowest = cheapest_gear(
        p, tab, gear, v, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis, p_chg,
        ev_allowed, hybrid_allowed,
    )  # fmt: skip
    if not cost_now < np.inf:
        best, best_cost, cost_now, lowest = cheapest_gear(
            p, tab, gear, v, acc, brk, t_out_dem, t_brake_dem, s_factor, p_dis, p_chg,
            True, True,
        )  # fmt: skip
    if lowest == 0.0:
        # no gear tried keeps the shaft within its speeds: as far toward them as reaches
        w = gear_ratio(p, tab, gear) * p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS] * v
        step = -GEAR_REACH if w < p[L.P_IDLE_SPEED] else GEAR_REACH
        best = clip(gear + step, p[P_LOCKUP_MIN_GEAR], p[P_N_GEARS])
        best_cost = np.inf
        cost_now = np.nan
    elif best_cost == np.inf:
        best = lowest
    if not cost_now < np.inf:
        # the same way as the shift asked last, within its torque and inertia phases, a
        # kickdown would chain past the reach: the TCU runs one shift at a time
        chained = (best - gear) * cs[C_LAST_SHIFT_DIR] > 0.0
        if chained and cs[C_TIME_IN_GEAR] < p[P_TORQUE_PHASE] + p[P_INERTIA_PHASE]:
            return gear
    else:
        reverses = (best - gear) * cs[C_LAST_SHIFT_DIR] < 0.0
        wait = p[P_MIN_TIME_IN_GEAR] * (GEAR_REVERSAL_WAIT if reverses else 1.0)
        if best == gear or cs[C_TIME_IN_GEAR] < wait:
            return gear
        shifts = abs(best - gear)
        if reverses:
            shifts += 1.0  # a reversal repays the shift it undoes too
        shift_cost = s_factor * GEAR_SHIFT_LOSS_J / p[L.P_FUEL_LHV] * shifts
        saving = (cost_now - best_cost) * GEAR_HORIZON_S
        if saving <= shift_cost + GEAR_HYSTERESIS * abs(cost_now) * GEAR_HORIZON_S:
            return gear
    if best != gear:
        cs[C_LAST_SHIFT_DIR] = 1.0 if best > gear else -1.0
        cs[C_GEAR_CMD] = best
        cs[C_TIME_IN_GEAR] = 0.0
    return best


@kernel
def scu_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller of the P2 hybrid (8 ms) — ours.

    * Traction: ECMS over electric drive and the engine-machine splits (see the module);
      the engine starts through K0 when the split wins by the hysteresis margin (or electric
      drive cannot meet the demand) and stops when electric drive wins, within least on and
      off times.
    * Braking: the engine stops (K0 opens); the machine regenerates as much of the demanded
      braking as its window allows through a locked converter, the friction brakes add the
      rest. Accelerator released: the machine drags as the engine would.
    * At rest: idle stop; below the idle-stop SOC the engine runs and charges.
    """
    v = x[L.X_VEHICLE_SPEED]
    w_m = x[L.X_INPUT_SPEED]
    w_e = x[L.X_ENGINE_SPEED]
    soc = x[L.X_SOC]
    fd = p[L.P_FINAL_DRIVE_RATIO]
    eta_fd = p[L.P_FINAL_DRIVE_EFFICIENCY]
    idle = p[L.P_IDLE_SPEED]
    w_m_pos = w_m if w_m > 0.0 else 0.0
    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_out_dem = driver_demand(
        p, tab, acc, brk, v, grade
    )
    filter_demand(cs, p, p_wheel_dem, acc, dt)
    p_dis, p_chg = battery_power_limits(p, tab, soc, x[L.X_BATTERY_TEMP_K])
    phase = cs[C_P2_PHASE]
    cs[L.C_ENGINE_TIMER] += dt
    s_factor = clip(p[L.P_ECMS_S0] + p[L.P_ECMS_KP] * (p[L.P_SOC_TARGET] - soc), S_MIN, S_MAX)
    cs[L.C_ECMS_S] = s_factor

    timer = cs[L.C_ENGINE_TIMER]
    # a running engine stops only SOC_STOP_MARGIN above the SOC below which it must run
    soc_low = p[L.P_SOC_LOW] + (SOC_STOP_MARGIN if phase == PHASE_ON else 0.0)
    may_stop = (
        p[L.P_IDLE_STOP] > 0.5
        and soc > soc_low
        and engine_warmed(cs, p, x[L.X_ENGINE_TEMP_K])
        and not battery_too_cold_to_crank(p, x)
    )

    # --- the gear: the ECMS's on the locked converter, the schedule below lock-up speed;
    # the modes tried are those the engine's phase may take now (least on and off times).
    # It reads the demand of the filtered pedal, as the schedule does: the driver's answer to
    # a shift's torque phase would otherwise kick the shift straight back down
    pedal = filtered_pedal(cs, x, p, acc, dt)
    if p[P_P2_GEAR_BY_ECMS] > 0.5 and v >= p[P_LOCKUP_MIN_SPEED]:
        running = phase != PHASE_OFF
        ev_allowed = may_stop and (not running or timer >= ENGINE_MIN_ON_S)
        hybrid_allowed = running or timer >= ENGINE_MIN_OFF_S or not may_stop
        t_out_pedal = t_out_dem / acc * pedal if acc > 0.0 else 0.0
        gear = ecms_gear(cs, p, tab, v, acc, brk, t_out_pedal, t_brake_dem, s_factor, p_dis,
                         p_chg, ev_allowed, hybrid_allowed, dt)  # fmt: skip
    else:
        gear = scheduled_gear(cs, p, tab, v, pedal, dt, acc)
    gear, lockup, t_in_dem, g, share_lu, t_turbine = demand_in_gear(
        x, p, tab, gear, pedal, t_out_dem
    )
    t_m_min, t_m_max = isa_limits(p, tab, w_m_pos, p_dis, p_chg)

    # --- what ECMS wants: electric drive or the best split of the running engine
    w_eval = w_m_pos if w_m_pos > idle else idle
    t_e_best, cost_hybrid = ecms_best_split(p, tab, w_eval, t_in_dem, t_m_min, t_m_max, s_factor)
    if acc > 0.0:
        ev_ok = t_in_dem <= EV_TORQUE_SHARE * t_m_max and may_stop
        cost_ev = electric_cost(p, tab, w_m_pos, t_in_dem, s_factor) if ev_ok else np.inf
        if phase == PHASE_ON:
            ev_wins = cost_ev < (1.0 - ECMS_HYSTERESIS) * cost_hybrid
            ev_easy = t_in_dem <= EV_STOP_SHARE * t_m_max
            want = not (ev_wins and ev_easy) or timer < ENGINE_MIN_ON_S
        else:
            # within the least off time only a demand beyond the machine's whole window (or a
            # low SOC) restarts it: the dip while K0 opens made the driver's pedal ask above
            # the electric share at once, and the engine was re-engaged within a tick or two
            # of nearly every stop, each time for another least on time
            must = t_in_dem > t_m_max or not may_stop
            want = must or (
                timer >= ENGINE_MIN_OFF_S
                and (not ev_ok or cost_hybrid < (1.0 - ECMS_HYSTERESIS) * cost_ev)
            )
    elif phase == PHASE_ON:
        # the engine stops at rest, braking, or after a coast of ENGINE_COAST_STOP_S, once it
        # has run its least time (at rest at once)
        ends = v < 0.1 or brk > 0.0 or cs[L.C_OVERRUN_TIMER] > ENGINE_COAST_STOP_S
        want = not (may_stop and ends and (timer >= ENGINE_MIN_ON_S or v < 0.1))
    else:
        want = not may_stop

    # --- engine start and stop through K0
    locked = x[L.X_K0] > K0_OPEN and w_e > 1.0 and abs(w_e - w_m) < LOCKED_SLIP_RAD_S
    if phase == PHASE_ON and not want:
        phase = PHASE_OFF
        cs[L.C_ENGINE_TIMER] = 0.0
        status[L.S_ENGINE_STOPS] += 1.0
    elif phase == PHASE_OFF and want:
        phase = PHASE_CRANKING
        cs[C_P2_FUELLED] = 0.0
        # a start counts when it cranks a stopped engine; one still spinning down from its
        # stop is only re-engaged
        cs[C_P2_CRANKED] = 1.0 if w_e < p[L.P_ENGINE_START_SPEED] else 0.0
    if phase == PHASE_CRANKING:
        if w_e >= p[L.P_ENGINE_START_SPEED]:
            cs[C_P2_FUELLED] = 1.0
        if cs[C_P2_FUELLED] > 0.5 and locked:
            phase = PHASE_ON
            cs[L.C_ENGINE_TIMER] = 0.0
            status[L.S_ENGINE_STARTS] += cs[C_P2_CRANKED]
    cs[C_P2_PHASE] = phase
    cs[L.C_ENGINE_RUNNING] = 1.0 if phase == PHASE_ON else 0.0

    t_brake_req = t_brake_dem
    t_engine_req = 0.0
    fuel_on = 0.0
    engine_on = 0.0
    k0_req = 0.0
    # regeneration reaches the wheels through a locked converter only
    k_regen = g * fd * (2.0 - eta_fd)
    t_drag = motoring_torque(p, tab, w_m_pos) * share_lu  # what the engine would drag
    if acc > 0.0:
        t_m_req = t_in_dem
        mode = L.MODE_ELECTRIC
    elif brk > 0.0 and v > p[L.P_REGEN_MIN_SPEED] and share_lu > 0.9:
        t_m_req = -t_brake_dem / k_regen + t_drag
        if t_m_req < t_m_min:
            t_m_req = t_m_min
        t_brake_req = t_brake_dem + (t_m_req - t_drag) * k_regen
        if t_brake_req < 0.0:
            t_brake_req = 0.0
        mode = L.MODE_REGEN
    elif v > 0.1:
        t_m_req = t_drag
        mode = L.MODE_ENGINE_OFF
    else:
        t_m_req = 0.0
        mode = L.MODE_STANDSTILL
    if phase == PHASE_CRANKING:
        # K0 slips at the start torque; the machine gives it on top of the drive, and spins
        # the shaft up to idle first when it turns slower (at rest)
        k0_req = p[P_K0_START_TORQUE] / p[P_K0_CAPACITY]
        if not locked:
            t_m_req += clip(x[L.X_K0], 0.0, 1.0) * p[P_K0_CAPACITY]
        if w_m < idle:
            t_m_req += SPIN_UP_GAIN_N_M_PER_RAD_S * (idle - w_m)
        if cs[C_P2_FUELLED] > 0.5:
            fuel_on = 1.0
            engine_on = 1.0
            t_engine_req = SYNC_GAIN_N_M_PER_RAD_S * (w_m - w_e)
            if t_engine_req < 0.0:
                t_engine_req = 0.0
        mode = L.MODE_CRANKING
    elif phase == PHASE_ON:
        k0_req = 1.0
        engine_on = 1.0
        fuel_on = 1.0
        if acc > 0.0 or v < 0.1:
            t_engine_req = t_e_best
            t_m_req = clip(t_in_dem - t_e_best, t_m_min, t_m_max)
            mode = L.MODE_TRACTION
            if t_m_req > 1.0:
                mode = L.MODE_ASSIST
            elif t_m_req < -1.0:
                mode = L.MODE_CHARGE
        else:
            # overrun with the engine running (until it stops, or kept for a low SOC): fuel
            # cut at once, the engine dragged on K0 (the ECU resumes the fuel below its
            # resume speed); the machine adds only what the engine's drag does not give
            mode = L.MODE_OVERRUN
            fuel_on = 0.0
            t_m_req = t_m_req - t_drag
    write_requests(
        r, t_engine_req, 0.0, t_brake_req, t_m_req, fuel_on, engine_on, idle, p_wheel_dem, mode
    )
    r[L.R_GEAR] = gear
    r[L.R_LOCKUP] = lockup
    r[L.R_TURBINE_TORQUE] = t_turbine
    r[L.R_OUTPUT_SPEED] = fd / p[L.P_WHEEL_RADIUS] * v
    r[L.R_K0] = k0_req


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU at the engine shaft's speed, MCU at the machine's, BCU, and K0's
    actuator command. While upshifting, the TCU's torque reduction comes off the engine's
    request first, then the machine's (the engine's inertia counts when K0 is locked)."""
    t_engine = r[L.R_ENGINE_TORQUE]
    t_machine = r[L.R_ISA_TORQUE]
    cut = shift_torque_reduction(u, x, p, tab)
    if cut > 0.0:
        if u[L.U_CLUTCH_LOCKED] > 0.5:
            cut *= 1.0 + p[P_ENGINE_INERTIA] * p[L.P_INV_INPUT_INERTIA]
        from_engine = cut if cut < t_engine else (t_engine if t_engine > 0.0 else 0.0)
        r[L.R_ENGINE_TORQUE] = t_engine - from_engine
        r[L.R_ISA_TORQUE] = t_machine - (cut - from_engine)
    ecu_step_at(u, r, cs, p, tab, dt, x[L.X_ENGINE_SPEED])
    mcu_step(u, r, cs, x, p, tab, dt, status, x[L.X_INPUT_SPEED])
    r[L.R_ENGINE_TORQUE] = t_engine
    r[L.R_ISA_TORQUE] = t_machine
    bcu_step(u, r, p)
    u[L.U_K0] = clip(r[L.R_K0], 0.0, 1.0)


@template
def p2_interval_events(x, u, p, tab, aux, work, status):
    """Events at a communication point: the shift clutches; the shafts stop at rest; a
    slipping K0 locks if the locked torque is within its capacity (tried with this
    architecture's derivative), a locked one slips when its torque exceeds it."""
    shift_events(x, u, p, tab, status)
    vehicle_stop_with_turbine(x, p, tab, u)
    clamp_shaft_at_rest(x, p)
    tried = k0_lock_candidate(x, u, p)
    holds = False
    if tried:
        u[L.U_CLUTCH_LOCKED] = 1.0
        plant_derivatives(x, u, p, tab, work[3], aux)  # noqa: F821 (bound per architecture)
        holds = abs(aux[L.A_K0_TORQUE]) < 0.98 * clip(x[L.X_K0], 0.0, 1.0) * p[P_K0_CAPACITY]
    k0_events_after(x, u, p, aux, status, tried, holds)


def _bindings(vehicle):
    return "p2_at", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": scu_step,
        "transmission_step": tcu_step,
        "local_step": local_step,
        "interval_events": p2_interval_events,
    }


def pack_engine_shaft_of(vehicle, packing) -> None:
    """The engine on a shaft of its own: its inertia leaves the input (machine) shaft."""
    pack_engine_of(vehicle, packing)
    packing.maps["engine_inertia_kg_m2"] = packing.p[L.P_INPUT_INERTIA]
    packing.p[L.P_INPUT_INERTIA] = 0.0


def pack_k0_of(vehicle, packing) -> None:
    """K0 between the engine and the machine shaft (after the machine and the converter)."""
    pack_k0(vehicle.k0_clutch, packing.maps["engine_inertia_kg_m2"], packing.p)


def pack_p2_supervisor_of(vehicle, packing) -> None:
    """The automatic's schedule and lock-up, the hybrid's settings, and the wheel-torque
    envelope of engine and machine together (what the full accelerator asks for)."""
    at_pack_supervisor_of(vehicle, packing)
    sup = vehicle.supervisor
    p = packing.p
    pack_hybrid_settings(sup, p)
    p[L.P_ECMS_S0] = sup.ecms_equivalence_factor
    p[L.P_ECMS_KP] = sup.ecms_soc_gain
    p[P_P2_GEAR_BY_ECMS] = 1.0 if sup.gear_choice == "ecms" else 0.0
    w_top_rad_s = min(vehicle.engine.max_speed_rpm * RAD_S_PER_RPM,
                      packing.maps["isa_map"].max_speed_rad_s)  # fmt: skip
    p[P_P2_SHAFT_MAX_SPEED] = w_top_rad_s
    p[L.P_V_GRID0], p[L.P_V_INV_DV] = grid_descriptor(ENVELOPE_SPEED_GRID_M_S, "P2 speed")
    packing.tables[L.T_MAX_WHEEL_TORQUE] = wheel_torque_envelope_n_m(
        vehicle.engine,
        vehicle.torque_converter,
        vehicle.gearbox,
        vehicle.body.wheel_radius_m,
        vehicle.isa,
    )


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    """As the automatic's (engine at idle, or rolling in the schedule's gear), K0 engaged and
    locked, the battery at its initial SOC."""
    at_initial_state(vehicle, v0_m_s, initial_soc, packing)
    x0 = packing.x0
    x0[L.X_ENGINE_SPEED] = x0[L.X_INPUT_SPEED]
    x0[L.X_K0] = 1.0
    x0[L.X_E_ENGINE_KINETIC] = 0.5 * packing.p[P_ENGINE_INERTIA] * x0[L.X_ENGINE_SPEED] ** 2
    x0[L.X_SOC] = initial_soc
    set_tolerances(packing, ISA_STATES, BATTERY_STATES, K0_STATES)


def _summary(vehicle, packing, x0, x1, status, audit, duration_s):
    """Fuel and SOC figures, shifts per kilometre, engine starts through K0."""
    s = fuel_summary(packing, x0, x1, status, audit, duration_s)
    s.update(battery_summary(x0, x1, status, audit))
    distance_km = (x1[L.X_DISTANCE] - x0[L.X_DISTANCE]) / 1000.0
    s["gear_shifts"] = status[L.S_GEAR_SHIFTS]
    s["shifts_per_km"] = status[L.S_GEAR_SHIFTS] / distance_km if distance_km > 0 else 0.0
    s["engine_starts"] = status[L.S_ENGINE_STARTS]
    s["engine_stops"] = status[L.S_ENGINE_STOPS]
    s["k0_locks"] = status[L.S_CLUTCH_LOCKS]
    s["k0_unlocks"] = status[L.S_CLUTCH_UNLOCKS]
    return s


def _sensors(stepped) -> dict[str, float]:
    """The P2's sensors at a tick: the automatic's (gear, shift, turbine, lock-up), the engine
    on its own shaft, K0, the machine on the input shaft, the battery."""
    x, u = stepped.x, stepped.arrays.u
    values = at_sensors(stepped)
    values.update(hc.engine_sensors(stepped, float(x[L.X_ENGINE_SPEED])))
    battery = hc.battery_sensors(stepped)
    values.update(battery)
    values.update(hc.motor_sensors(stepped, float(x[L.X_INPUT_SPEED]), 0.0, battery))
    values["k0_engagement"] = float(x[L.X_K0])
    values["k0_locked"] = 1.0 if u[L.U_CLUTCH_LOCKED] > 0.5 else 0.0
    return values


def _limits(p) -> dict[str, tuple[float, float]]:
    return at_limits(p) | hc.common_limits(p) | {"k0": (0.0, 1.0)}


def _bus(r, x, p, tab) -> None:
    """What the TCU reads beside a user's commands (the automatic's), the engine's on/off
    left as the controller asked."""
    engine_on = r[L.R_ENGINE_ON]
    at_tcu_bus(r, x, p, tab)
    r[L.R_ENGINE_ON] = engine_on


#: a user's controller commands the engine, the machine, K0, the gear, the lock-up and the
#: brakes; the engine starts when it slips K0 with the machine's torque and fuels it
CONTROL = ControlInterface(
    commands=hc.command_slots(
        "engine_torque_n_m",
        "motor_torque_n_m",
        "k0",
        "gear",
        "lockup",
        "brake_torque_n_m",
        "fuel_on",
        "engine_on",
    ),
    required=("engine_torque_n_m", "motor_torque_n_m", "gear", "brake_torque_n_m"),
    sensors=hc.ENGINE_SENSORS
    + ("gear", "shifting", "turbine_speed_rad_s", "lockup_engagement")
    + ("k0_engagement", "k0_locked")
    + hc.MOTOR_SENSORS
    + hc.BATTERY_SENSORS,
    defaults=(("k0", 1.0), ("lockup", 0.0), ("fuel_on", 1.0), ("engine_on", 1.0)),
    limits=_limits,
    read=_sensors,
    bus=_bus,
    integers=("gear",),
)


ARCHITECTURE = Architecture(
    name="p2_at",
    description="P2 hybrid: engine, K0 clutch, machine, torque converter, stepped automatic",
    required_tables=(
        "engine",
        "k0_clutch",
        "isa",
        "battery",
        "torque_converter",
        "gearbox",
        "shift_schedule",
        "body",
        "accessory",
        "supervisor",
    ),
    components=(
        pack_engine_shaft_of,
        pack_converter_of,
        pack_gearbox_of,
        at_pack_body_of,
        pack_isa_of,
        pack_battery_of,
        pack_k0_of,
        pack_driver_of,
        pack_p2_supervisor_of,
    ),
    bindings=_bindings,
    initial_state=_initial_state,
    summary=_summary,
    audit_terms=ENGINE_AUDIT + AT_AUDIT + BODY_AUDIT + ISA_AUDIT + BATTERY_AUDIT + K0_AUDIT,
    channels=ENGINE_LOG
    + AT_LOG
    + ISA_LOG
    + BATTERY_LOG
    + K0_LOG
    + ("mode", "wheel_power_demand_w"),
    has_engine=True,
    has_battery=True,
    optional_tables=("engine_thermal",),
    n_states=L.N_STATES,  # the engine's thermal node and the cell temperature are last
    unused_fields=(
        "supervisor.governor_gain_n_m_per_rad_s",
        "supervisor.engine_speed_rate_up_rpm_s",
        "supervisor.engine_speed_rate_down_rpm_s",
        "supervisor.power_filter_s",
        "supervisor.stratified_torque_margin",
        "supervisor.engine_off_vehicle_speed_km_h",
        # a running engine on overrun has its fuel cut at once; the ECU resumes it below
        # fuel_resume_speed_rpm
        "supervisor.fuel_cut_speed_rpm",
    ),
    control=CONTROL,
)
