"""The paper's hybrid: a parallel P1 mild hybrid, the baseline with a 15 kW integrated
starter alternator (ISA) on the crankshaft and a 6 Ah / 144 V NiMH battery (paper Table 3,
§3.2). The input shaft carries engine, flywheel and ISA; the IVT, its clutch and the final
drive join it to the vehicle; the accessory is electrical, on the battery.

Strategies (``supervisor.strategy``), chosen when the run is packed: ``ecms`` (an equivalent-
consumption minimisation tabulated before the run) or ``rule_based`` (the baseline's optimal
line with SOC-proportional charging and assist above a share of full load).
"""

from __future__ import annotations

from functools import lru_cache

from ..components import maps
from ..components.battery_kernels import AUDIT_TERMS as BATTERY_AUDIT
from ..components.battery_kernels import LOG_CHANNELS as BATTERY_LOG
from ..components.battery_kernels import STATES as BATTERY_STATES
from ..components.battery_kernels import battery_too_cold_to_crank, pack_battery, warm_current
from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import bcu_step
from ..components.engine_kernels import AUDIT_TERMS as ENGINE_AUDIT
from ..components.engine_kernels import (
    ecu_step_at,
    engine_warmed,
    fuelled_rate,
    full_load_torque,
    motoring_torque,
)
from ..components.isa_kernels import AUDIT_TERMS as ISA_AUDIT
from ..components.isa_kernels import LOG_CHANNELS as ISA_LOG
from ..components.isa_kernels import STATES as ISA_STATES
from ..components.isa_kernels import (
    machine_loss_power,
    machine_on_battery,
    machine_window,
    mcu_step,
    pack_machine,
)
from ..components.ivt_kernels import AUDIT_TERMS as IVT_AUDIT
from ..components.ivt_kernels import ivt_loss_at, tcu_step
from ..controllers.driver_kernels import driver_step
from ..controllers.supervisor_kernels import (
    driver_demand,
    ecms_factor_index,
    ecms_lookup,
    equivalence_factor,
    filter_demand,
    fuel_cut_allowed,
    leading_ratio,
    rate_limited_target,
    write_requests,
)
from ..controllers.tables import BatteryPrice, build_ecms_tables, pack_ecms_tables
from ..core import layout as L
from ..core.ambient import accessory_elec_power_w
from ..core.assemble import template
from ..core.interp import clip, lookup2
from ..core.jit import inline_kernel, kernel
from ..core.table_cache import disk_cached
from ..units import RAD_S_PER_RPM
from .base import Architecture, set_tolerances
from .fuel import battery_summary, fuel_summary
from .ivt_driveline import (
    IVT_CHANNELS,
    IVT_COMPONENTS,
    IVT_CONTROL,
    engine_on_shaft,
    ivt_initial_state,
    ivt_interval_events,
    planning_engine,
    shaft_to_vehicle,
)

#: the hybrid's engine runs at least this long before stopping again while rolling [s]
ENGINE_MIN_ON_S = 2.0
#: accelerator pedal that restarts a stopped engine [-]
ENGINE_START_PEDAL = 0.02
#: after this long cranking, fuel comes on from half the start speed [s]
CRANK_TIMEOUT_S = 0.6


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``.

    The input shaft carries the engine's and the ISA's torques; the ISA's electrical power and
    the accessory's are the battery's terminal power; the IVT and clutch join the shaft to the
    vehicle, which the road load and the brakes resist.
    """
    w, fade_w, t_engine, t_accessory = engine_on_shaft(x, u, p, tab, dx, aux)
    t_isa = machine_on_battery(x, u, p, tab, dx, aux, w)
    shaft_to_vehicle(x, u, p, tab, dx, aux, t_engine + t_isa - t_accessory, fade_w)
    dx[L.X_E_ACCESSORY] = t_accessory * w + accessory_elec_power_w(p, u)


@kernel
def ecms_split(cs, p, tab, p_f, v, soc):
    """ECMS: engine speed [rad/s], ISA torque [N m] and whether the ISA alone drives, from the
    tables at the filtered wheel power, the speed and ``s = s0 + K (SOC_target - SOC)``."""
    s_index = ecms_factor_index(cs, p, soc)
    w_opt = ecms_lookup(tab, p, L.T_ECMS_SPEED, s_index, p_f, v)
    t_isa_opt = ecms_lookup(tab, p, L.T_ECMS_ISA, s_index, p_f, v)
    electric = ecms_lookup(tab, p, L.T_ECMS_FUEL_CUT, s_index, p_f, v)
    return w_opt, t_isa_opt, electric


@kernel
def ecms_assist(p, t_in_req, full, t_isa_req, t_isa_min, t_isa_max):
    """ECMS: the tables already chose the ISA torque."""
    return t_isa_req


@kernel
def rule_split(cs, p, tab, p_f, v, soc):
    """Rule-based: the engine on the baseline's optimal line; charge in proportion to the SOC
    deficit (ADVISOR PTC_PAR style); never ISA alone."""
    w_opt = lookup2(
        tab, p, L.T_OPTIMAL_SPEED,
        p[L.P_PW_GRID0], p[L.P_PW_INV_DPW], p[L.P_V_GRID0], p[L.P_V_INV_DV], p_f, v,
    )  # fmt: skip
    return w_opt, -p[L.P_RULE_CHARGE_GAIN] * (p[L.P_SOC_TARGET] - soc), 0.0


@kernel
def rule_assist(p, t_in_req, full, t_isa_req, t_isa_min, t_isa_max):
    """Rule-based: the ISA assists above a share of the engine's full load."""
    if t_in_req > p[L.P_RULE_ASSIST_FRACTION] * full:
        return clip(t_in_req - p[L.P_RULE_ASSIST_FRACTION] * full, t_isa_min, t_isa_max)
    return t_isa_req


@inline_kernel
def chemical_power(p, tab, soc, terminal_w):
    """The battery's chemical power [W] at terminal power ``terminal_w`` [W] (negative
    charging): the internal-resistance model at ``soc``, the coulombic efficiency on charge
    (warm cells; as the ECMS tables price it, ``controllers.tables.chemical_power_w``)."""
    ocv, current_a = warm_current(p, tab, soc, terminal_w)
    if current_a != current_a:
        return 1e300
    if current_a < 0.0:
        return ocv * current_a * p[L.P_COULOMBIC_EFFICIENCY]
    return ocv * current_a


#: engine torques the ECMS tries while the car brakes, from zero to what the ISA can absorb
N_OVERRUN_TORQUES = 6


@inline_kernel
def fuelled_braking(p, tab, soc, price, bus_w, w, w_pos, t_drive, t_isa_min, full):
    """The least cost [kg/s] (fuel plus ``price`` times the battery's chemical power) of the
    engine fuelled at shaft speed ``w`` [rad/s] while the shaft needs ``t_drive`` [N m] (< 0:
    braking), and its engine torque: N_OVERRUN_TORQUES torques from zero (idling on the shaft,
    the ISA taking all the braking) to what the ISA can absorb within its window."""
    t_hi = t_drive - t_isa_min  # engine torque with the ISA at its generating limit
    if t_hi > full:
        t_hi = full
    if t_hi < 0.0:
        t_hi = 0.0
    best = 1e300
    best_t = 0.0
    for i in range(N_OVERRUN_TORQUES):
        t_e = t_hi * i / (N_OVERRUN_TORQUES - 1)
        t_isa = clip(t_drive - t_e, t_isa_min, 0.0)
        p_el = t_isa * w + machine_loss_power(p, tab, w_pos, t_isa)
        cost = fuelled_rate(p, tab, w_pos, t_e) + price * chemical_power(p, tab, soc, p_el + bus_w)
        if cost < best:
            best = cost
            best_t = t_e
        if t_hi <= 0.0:
            break
    return best, best_t


@kernel
def ecms_overrun(p, tab, soc, w, t_drive_need, t_motoring, t_isa_min, full, fuelled_only):
    """ECMS while the car coasts or brakes (issue 13 item 3): the engine torque [N m] that
    costs least, fuel plus ``s`` times the battery's chemical power, with the ISA absorbing the
    braking and the engine's torque; -1 cuts the fuel (the ISA then absorbs the braking less
    the dragged engine's friction), not a choice when ``fuelled_only``. A P1's engine turns
    with the wheels either way, so a fuelled engine trades its friction for fuel at a marginal
    efficiency the bound uses while braking; at zero torque it idles on the shaft and the ISA
    takes all of the braking."""
    price = equivalence_factor(p, soc) / p[L.P_FUEL_LHV]
    bus_w = p[L.P_ACCESSORY_ELEC_POWER]
    w_pos = w if w > 0.0 else 0.0
    cost, t_e = fuelled_braking(p, tab, soc, price, bus_w, w, w_pos, t_drive_need, t_isa_min, full)
    if fuelled_only:
        return t_e
    t_cut = clip(t_drive_need - t_motoring, t_isa_min, 0.0)
    p_el = t_cut * w + machine_loss_power(p, tab, w_pos, t_cut)
    return t_e if cost < price * chemical_power(p, tab, soc, p_el + bus_w) else -1.0


@kernel
def rule_overrun(p, tab, soc, w, t_drive_need, t_motoring, t_isa_min, full, fuelled_only):
    """Rule-based: the fuel stays cut while the car coasts or brakes."""
    return -1.0


@inline_kernel
def coast_brake_torque(p, tab, w_out, fd, eta_fd):
    """The wheel braking torque [N m] the engine alone gives when it is dragged at the fuel-cut
    speed (or at the top ratio below it) by a car coasting at IVT output speed ``w_out``: what
    the driver's coast feels like, which the hybrid regenerates instead of burning in friction."""
    ratio_c = clip(w_out / p[L.P_FUEL_CUT_SPEED], 0.05, p[L.P_RATIO_MAX])
    w_c = w_out / ratio_c
    t_drag = -motoring_torque(p, tab, w_c)
    t_wheel = fd * (2.0 - eta_fd) * t_drag / ratio_c
    return t_wheel if t_wheel > 0.0 else 0.0


#: engine speeds the drag speed is chosen from, between the lowest the ratio allows (above the
#: ECU's fuel-resume speed) and the fuel-cut speed
N_DRAG_SPEEDS = 6
#: the drag speed is kept this far above the resume speed, so the ECU does not refuel
DRAG_MARGIN = 1.03


@inline_kernel
def least_loss_drag_speed(p, tab, w_out, t_brake_wheel, t_isa_min, fd, eta_fd):
    """The engine speed [rad/s] at which braking the wheels by ``t_brake_wheel`` [N m] at IVT
    output speed ``w_out`` returns the most electrical power: the engine's friction falls with
    its speed and the ISA's torque, hence its copper loss, rises (the ISA within its window
    ``t_isa_min``, taken at today's speed)."""
    w_hi = p[L.P_FUEL_CUT_SPEED]
    w_lo = DRAG_MARGIN * p[L.P_FUEL_RESUME_SPEED]
    w_top = w_out / p[L.P_RATIO_MAX]
    if w_top > w_lo:
        w_lo = w_top
    if w_lo >= w_hi:
        return w_lo
    t_out = -t_brake_wheel / (fd * (2.0 - eta_fd))
    best_w = w_hi
    best_p = 1e300
    for i in range(N_DRAG_SPEEDS):
        w = w_lo + (w_hi - w_lo) * i / (N_DRAG_SPEEDS - 1)
        ratio = w_out / w
        t_drive = ratio * t_out + ivt_loss_at(p, tab, ratio, t_out, w)
        t_isa = clip(t_drive - motoring_torque(p, tab, w), t_isa_min, 0.0)
        p_elec = t_isa * w + machine_loss_power(p, tab, w, t_isa)
        if p_elec < best_p:
            best_p = p_elec
            best_w = w
    return best_w


@kernel
def ecms_overrun_plan(p, tab, soc, w_out, t_brake_wheel, t_isa_min, fd, eta_fd):
    """ECMS while the car coasts or brakes: the engine speed [rad/s] to aim for and whether the
    engine stays fuelled, whichever costs least at steady state (fuel plus ``s`` times the
    battery's chemical power) when the wheels are braked by ``t_brake_wheel`` [N m]: the fuel
    cut at a speed between the resume and the fuel-cut speed (its friction brakes part of the
    wheels), or fuelled at a speed from idle up, at zero torque (idling on the shaft: the ISA
    takes all the braking) or charging as well. The ISA's window ``t_isa_min`` is today's."""
    price = equivalence_factor(p, soc) / p[L.P_FUEL_LHV]
    bus_w = p[L.P_ACCESSORY_ELEC_POWER]
    w_hi = p[L.P_FUEL_CUT_SPEED]
    w_top = w_out / p[L.P_RATIO_MAX]
    t_out = -t_brake_wheel / (fd * (2.0 - eta_fd))
    best_w = w_hi
    best_cost = 1e300
    best_fuelled = False
    for fuelled in range(2):
        w_lo = p[L.P_IDLE_SPEED] if fuelled == 1 else DRAG_MARGIN * p[L.P_FUEL_RESUME_SPEED]
        if w_top > w_lo:
            w_lo = w_top
        n = N_DRAG_SPEEDS if w_lo < w_hi else 1
        for i in range(n):
            w = w_lo + (w_hi - w_lo) * i / (N_DRAG_SPEEDS - 1) if n > 1 else w_lo
            ratio = w_out / w
            t_drive = ratio * t_out + ivt_loss_at(p, tab, ratio, t_out, w)
            if fuelled == 0:
                t_isa = clip(t_drive - motoring_torque(p, tab, w), t_isa_min, 0.0)
                p_el = t_isa * w + machine_loss_power(p, tab, w, t_isa)
                cost = price * chemical_power(p, tab, soc, p_el + bus_w)
                if cost < best_cost:
                    best_cost = cost
                    best_w = w
                    best_fuelled = False
                continue
            full = full_load_torque(p, tab, w)
            cost, _ = fuelled_braking(p, tab, soc, price, bus_w, w, w, t_drive, t_isa_min, full)
            if cost < best_cost:
                best_cost = cost
                best_w = w
                best_fuelled = True
    return best_w, best_fuelled


@kernel
def rule_overrun_plan(p, tab, soc, w_out, t_brake_wheel, t_isa_min, fd, eta_fd):
    """Rule-based: the fuel cut, the engine dragged at its least-loss speed."""
    return least_loss_drag_speed(p, tab, w_out, t_brake_wheel, t_isa_min, fd, eta_fd), False


@template
def scu_hybrid_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller of the hybrid (8 ms) — ours; the paper's Part II is not available.

    * Traction: an equivalent-consumption minimisation (ECMS) tabulated before the run gives,
      for the filtered wheel power, the vehicle speed and the equivalence factor
      ``s = s0 + K (SOC_target - SOC)``, the engine speed, the ISA torque and whether the ISA
      alone drives (engine dragged with fuel cut). The engine delivers the rest of the IVT
      input torque; assist covers what exceeds its full load.
    * Overrun above a minimum speed, braking or coasting (issue 13 item 3): the strategy's
      plan gives the engine speed to aim for and whether the engine stays fuelled. Rule-based
      (and the ECMS when that costs least): fuel cut at once (the ISA takes the torque step;
      no delay) down to the ECU's resume speed, the engine dragged at the speed where the
      braking returns the most electrical power (:func:`least_loss_drag_speed`: friction falls
      with speed, the ISA's copper loss rises). The ECMS may instead keep the engine fuelled
      from idle speed up, idling on the shaft or charging, so the ISA takes all the braking
      (:func:`ecms_overrun_plan`). The ISA generates as much of the braking as its envelope
      and the battery allow; the friction brakes add the rest of a pressed brake. Coasting,
      the braking is what the engine dragged at the fuel-cut speed would give
      (:func:`coast_brake_torque`), so the car coasts as the baseline does while the ISA
      recovers what the friction burnt.
    * Idle stop: the engine stops when the car stops (SOC permitting) and the ISA cranks it
      when the driver asks for torque again; cranking costs what it costs.
    """
    v = x[L.X_VEHICLE_SPEED]
    w = x[L.X_INPUT_SPEED]
    ratio = x[L.X_RATIO]
    soc = x[L.X_SOC]
    r_wheel = p[L.P_WHEEL_RADIUS]
    fd = p[L.P_FINAL_DRIVE_RATIO]
    eta_fd = p[L.P_FINAL_DRIVE_EFFICIENCY]
    k = fd / r_wheel
    w_out = k * v
    idle = p[L.P_IDLE_SPEED]
    w_pos = w if w > 0.0 else 0.0

    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_out_dem = driver_demand(
        p, tab, acc, brk, v, grade
    )
    filter_demand(cs, p, p_wheel_dem, acc, dt)

    t_isa_min, t_isa_max = machine_window(cs, p, tab, w_pos, soc, x[L.X_BATTERY_TEMP_K])
    t_motoring = motoring_torque(p, tab, w_pos)
    t_motoring *= clip(w / p[L.P_SPEED_REG_ENGINE], 0.0, 1.0)

    # --- engine start and stop
    # (hysteresis: the engine runs at least ENGINE_MIN_ON_S before it stops again while the
    # car still rolls, and restarts only on a clear accelerator demand)
    running = cs[L.C_ENGINE_RUNNING] > 0.5
    cranking = cs[L.C_CRANK_TIME] > 0.0
    cs[L.C_ENGINE_TIMER] += dt
    settled = cs[L.C_ENGINE_TIMER] > ENGINE_MIN_ON_S
    stopping = acc <= 0.0 and (v < 0.1 or (brk > 0.0 and v < p[L.P_ENGINE_OFF_SPEED] and settled))
    may_stop = (
        p[L.P_IDLE_STOP] > 0.5
        and soc > p[L.P_SOC_LOW]
        and engine_warmed(cs, p, x[L.X_ENGINE_TEMP_K])
        and not battery_too_cold_to_crank(p, x)
    )
    if running and stopping and may_stop:
        running = False
        cs[L.C_ENGINE_TIMER] = 0.0
        status[L.S_ENGINE_STOPS] += 1.0
    if not running and not cranking and (acc > ENGINE_START_PEDAL or not may_stop):
        cranking = True
    if cranking:
        cs[L.C_CRANK_TIME] += dt
        # fuel at the start speed, or sooner if the cranking drags on (weak ISA, low SOC)
        if w >= p[L.P_ENGINE_START_SPEED] or (
            cs[L.C_CRANK_TIME] > CRANK_TIMEOUT_S and w >= 0.5 * p[L.P_ENGINE_START_SPEED]
        ):
            cranking = False
            running = True
            cs[L.C_CRANK_TIME] = 0.0
            cs[L.C_ENGINE_TIMER] = 0.0
            status[L.S_ENGINE_STARTS] += 1.0
    cs[L.C_ENGINE_RUNNING] = 1.0 if running else 0.0

    t_brake_req = t_brake_dem
    t_isa_req = 0.0
    t_engine_req = 0.0
    fuel_on = 1.0
    engine_on = 1.0
    if cranking or not running:
        fuel_on = 0.0
        engine_on = 0.0
        cs[L.C_TARGET_SPEED] = idle
        w_target = idle
        # geared neutral as the car stops; the engine is decoupled and spins down. Cranking,
        # the ratio leads the demanded acceleration as in traction: the ISA moves the car off
        # while it spins the engine up to its start speed
        ratio_req = leading_ratio(p, w_out, k, a_dem, idle)
        if cranking:
            mode = L.MODE_CRANKING
            t_isa_req = t_isa_max
        else:
            mode = L.MODE_ENGINE_OFF
    elif acc > 0.0 or v < 0.1:
        # --- traction (or idling at rest)
        p_f = cs[L.C_POWER_FILT] if acc > 0.0 else 0.0
        w_opt, t_isa_opt, electric = traction_split(cs, p, tab, p_f, v, soc)  # noqa: F821
        if acc <= 0.0:
            w_opt = idle
        w_target, target_accel = rate_limited_target(cs, p, w_opt, dt)
        ratio_req = leading_ratio(p, w_out, k, a_dem, w_target)
        if acc <= 0.0:
            ratio_req = 0.0
        t_in_req = (
            ratio * t_out_dem
            + ivt_loss_at(p, tab, ratio, t_out_dem, w)
            + p[L.P_GOVERNOR_GAIN] * (w_target - w)
            + p[L.P_INPUT_INERTIA] * target_accel
        )
        mode = L.MODE_TRACTION
        done = False
        if electric > 0.5 and acc > 0.0:
            t_need = t_in_req - t_motoring
            if t_need <= t_isa_max:
                t_isa_req = t_need if t_need > t_isa_min else t_isa_min
                fuel_on = 0.0
                t_engine_req = 0.0
                mode = L.MODE_ASSIST
                done = True
        if not done:
            t_isa_req = clip(t_isa_opt, t_isa_min, t_isa_max)
            full = full_load_torque(p, tab, w_pos)
            t_engine_req = t_in_req - t_isa_req
            t_isa_req = assist_request(p, t_in_req, full, t_isa_req, t_isa_min, t_isa_max)  # noqa: F821
            t_engine_req = t_in_req - t_isa_req
            if t_engine_req > full:
                t_isa_req = clip(t_in_req - full, t_isa_min, t_isa_max)
                t_engine_req = t_in_req - t_isa_req
            if t_engine_req < 0.0:
                t_isa_req = clip(t_in_req, t_isa_min, t_isa_max)
                t_engine_req = t_in_req - t_isa_req
            if t_isa_req > 1.0:
                mode = L.MODE_ASSIST
            elif t_isa_req < -1.0:
                mode = L.MODE_CHARGE
    else:
        # --- overrun and braking: fuel cut, the engine dragged at its least-loss speed, the
        # ISA regenerating what the driver brakes and what the dragged engine would have
        mode = L.MODE_OVERRUN
        regen = v > p[L.P_REGEN_MIN_SPEED] and ratio > 0.05
        w_drag = p[L.P_FUEL_CUT_SPEED]
        plan_fuelled = False
        t_brake_need = t_brake_dem
        if regen:
            if brk <= 0.0:
                t_brake_need = coast_brake_torque(p, tab, w_out, fd, eta_fd)
            w_drag, plan_fuelled = overrun_plan(  # noqa: F821
                p, tab, soc, w_out, t_brake_need, t_isa_min, fd, eta_fd
            )
        w_target, target_accel = rate_limited_target(cs, p, w_drag, dt)
        ratio_req = leading_ratio(p, w_out, k, a_dem, w_target)
        if regen:
            # the ISA takes the torque step: no fuel-cut delay, down to the ECU's resume speed
            if w > p[L.P_FUEL_RESUME_SPEED] and not plan_fuelled:
                fuel_on = 0.0
        elif fuel_cut_allowed(cs, p, w):
            fuel_on = 0.0
        if regen:
            # wheel braking torque -> IVT output torque (power flows backwards: 2 - eta) -> input
            t_out_need = -t_brake_need / (fd * (2.0 - eta_fd))
            t_loss_need = ivt_loss_at(p, tab, ratio, t_out_need, w)
            t_drive_need = ratio * t_out_need + t_loss_need
            t_isa_req = clip(t_drive_need - t_motoring, t_isa_min, 0.0)
            # below the resume speed the ECU fuels the engine whatever the plan
            fuelled_only = plan_fuelled or w <= p[L.P_FUEL_RESUME_SPEED]
            full = full_load_torque(p, tab, w_pos)
            t_e = overrun_split(  # noqa: F821
                p, tab, soc, w, t_drive_need, t_motoring, t_isa_min, full, fuelled_only
            )
            if t_e >= 0.0:
                # fuelled: the ISA absorbs the braking and the engine's torque
                fuel_on = 1.0
                t_engine_req = t_e
                t_isa_req = clip(t_drive_need - t_e, t_isa_min, 0.0)
                t_motoring = t_e  # the shaft's engine torque, for the brakes' share below
            if brk > 0.0:
                t_regen_wheel = (
                    -fd * (2.0 - eta_fd) * (t_motoring + t_isa_req - t_loss_need) / ratio
                )
                if t_regen_wheel < 0.0:
                    t_regen_wheel = 0.0
                t_brake_req = t_brake_dem - t_regen_wheel
                if t_brake_req < 0.0:
                    t_brake_req = 0.0
            if t_isa_req < -1.0 or brk > 0.0:
                mode = L.MODE_REGEN

    write_requests(
        r,
        t_engine_req,
        ratio_req,
        t_brake_req,
        t_isa_req,
        fuel_on,
        engine_on,
        w_target,
        p_wheel_dem,
        mode,
    )


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU, BCU, and the MCU at the input-shaft speed (inlined: no call)."""
    ecu_step_at(u, r, cs, p, tab, dt, x[L.X_INPUT_SPEED])
    bcu_step(u, r, p)
    mcu_step(u, r, cs, x, p, tab, dt, status, x[L.X_INPUT_SPEED])


STRATEGY_HOOKS = {
    "ecms": {
        "traction_split": ecms_split,
        "assist_request": ecms_assist,
        "overrun_split": ecms_overrun,
        "overrun_plan": ecms_overrun_plan,
    },
    "rule_based": {
        "traction_split": rule_split,
        "assist_request": rule_assist,
        "overrun_split": rule_overrun,
        "overrun_plan": rule_overrun_plan,
    },
}


def _bindings(vehicle):
    strategy = vehicle.supervisor.strategy
    return f"p1_ivt_{strategy}", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": scu_hybrid_step,
        "transmission_step": tcu_step,
        "local_step": local_step,
        "interval_events": ivt_interval_events,
        **STRATEGY_HOOKS[strategy],
    }


@lru_cache(maxsize=16)
@disk_cached("p1_ecms_tables")
def ecms_tables(engine_params, ivt_params, isa_params, wheel_radius_m, battery_price, bus_power_w):
    """The ECMS tables of the strategy (cached): the battery priced by its chemical power."""
    return build_ecms_tables(
        maps.engine_map(engine_params),
        maps.ivt_map(ivt_params),
        maps.isa_map(isa_params),
        wheel_radius_m=wheel_radius_m,
        final_drive_ratio=ivt_params.final_drive_ratio,
        final_drive_efficiency=ivt_params.final_drive_efficiency,
        ratio_max=ivt_params.ratio_max,
        battery_price=battery_price,
        bus_power_w=bus_power_w,
    )


def ecms_table_args(vehicle) -> tuple:
    """What :func:`ecms_tables` is built from for ``vehicle`` (the key of both its caches)."""
    return (
        planning_engine(vehicle),
        vehicle.ivt,
        vehicle.isa,
        vehicle.body.wheel_radius_m,
        BatteryPrice.at(
            maps.battery_tables(vehicle.battery), price_soc(vehicle.supervisor.soc_target)
        ),
        vehicle.accessory.battery_power_w,
    )


def pack_isa_of(vehicle, packing) -> None:
    """The ISA on the crankshaft (its rotor adds to the input shaft's inertia)."""
    isa_map = maps.isa_map(vehicle.isa)
    packing.maps["isa_map"] = isa_map
    pack_machine(vehicle.isa, isa_map, packing.p, packing.tables, on_input_shaft=True)


def pack_battery_of(vehicle, packing) -> None:
    """The battery, and the electrical accessory on it."""
    tables_b = maps.battery_tables(vehicle.battery)
    packing.maps["battery_tables"] = tables_b
    pack_battery(tables_b, packing.p, packing.tables)
    # at the battery: through the accessory's DC/DC converter
    packing.p[L.P_ACCESSORY_ELEC_POWER] = vehicle.accessory.battery_power_w


def pack_hybrid_settings(sup, p) -> None:
    """What every hybrid strategy reads: idle stop, cranking, regeneration, the SOC target."""
    p[L.P_SOC_TARGET] = sup.soc_target
    p[L.P_IDLE_STOP] = 1.0 if sup.idle_stop else 0.0
    p[L.P_SOC_LOW] = sup.idle_stop_min_soc
    p[L.P_ENGINE_START_SPEED] = sup.engine_start_speed_rpm * RAD_S_PER_RPM
    p[L.P_REGEN_MIN_SPEED] = sup.regen_min_vehicle_speed_km_h / 3.6
    p[L.P_ENGINE_OFF_SPEED] = sup.engine_off_vehicle_speed_km_h / 3.6


def price_soc(soc_target: float) -> float:
    """The SOC the ECMS tables price the battery at: the target to the nearest 0.1. The paper
    pack's OCV and resistances move < 0.5 % and 1 % over +-0.05 SOC, and a sweep over the
    target then builds its tables once per worker (0.4 s each)."""
    return round(10.0 * soc_target) / 10.0


def pack_hybrid_supervisor_of(vehicle, packing) -> None:
    """Idle stop, cranking, regeneration, the SOC target and the strategy's own settings."""
    sup = vehicle.supervisor
    p = packing.p
    pack_hybrid_settings(sup, p)
    if sup.strategy == "rule_based":
        p[L.P_RULE_CHARGE_GAIN] = sup.rule_charge_gain_n_m
        p[L.P_RULE_ASSIST_FRACTION] = sup.rule_assist_fraction
        return
    p[L.P_ECMS_S0] = sup.ecms_equivalence_factor
    p[L.P_ECMS_KP] = sup.ecms_soc_gain
    ecms = ecms_tables(*ecms_table_args(vehicle))
    packing.maps["ecms_tables"] = ecms
    pack_ecms_tables(
        p,
        packing.tables,
        ecms.s_grid,
        ecms.wheel_power_grid_w,
        ecms.speed_grid_m_s,
        {
            L.T_ECMS_SPEED: ecms.engine_speed_rad_s,
            L.T_ECMS_ISA: ecms.isa_torque_n_m,
            L.T_ECMS_FUEL_CUT: ecms.fuel_cut,
        },
    )


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    ivt_initial_state(vehicle, v0_m_s, packing)
    packing.x0[L.X_SOC] = initial_soc
    set_tolerances(packing, ISA_STATES, BATTERY_STATES)


def _summary(vehicle, packing, x0, x1, status, audit, duration_s):
    s = fuel_summary(packing, x0, x1, status, audit, duration_s)
    s.update(battery_summary(x0, x1, status, audit))
    return s


ARCHITECTURE = Architecture(
    name="p1_ivt",
    description="engine, crankshaft ISA and battery, IVT (the paper's parallel mild hybrid)",
    required_tables=("engine", "ivt", "body", "accessory", "supervisor", "isa", "battery"),
    components=IVT_COMPONENTS[:-1]
    + (pack_isa_of, pack_battery_of, IVT_COMPONENTS[-1], pack_hybrid_supervisor_of),
    bindings=_bindings,
    initial_state=_initial_state,
    summary=_summary,
    audit_terms=ENGINE_AUDIT + IVT_AUDIT + BODY_AUDIT + ISA_AUDIT + BATTERY_AUDIT,
    channels=IVT_CHANNELS + ISA_LOG + BATTERY_LOG,
    has_engine=True,
    has_battery=True,
    optional_tables=("engine_thermal",),
    n_states=L.N_STATES,  # the engine's thermal node and the cell temperature are last
    control=IVT_CONTROL,
)
