"""The generic multi-rate co-simulation loop (paper §4.2, Fig. 10), written once for every
architecture.

At each communication point the discrete controllers whose period has come run and update
their held outputs (zero-order hold); the plant is then integrated over one communication
interval by its own solver; events (clutch lock and unlock, standstill, engine stop) are
handled at the communication points, and every ``log_every`` intervals a row is logged.
Rate transitions: the 8 ms SCU/TCU read the latest 1 kHz values; the 1 kHz units hold the
latest SCU requests.

The functions here are *templates*: they call the architecture's kernels by the hook names of
:data:`hevsim.core.assemble.HOOKS` (``plant_derivatives``, ``supervisor_step``, ...), and
:func:`hevsim.core.assemble.specialise` compiles one copy per architecture with those names
bound. The integrators are the plant's "own variable-step solver": an embedded Heun–Euler 2(1)
pair with error control, or fixed-step classical RK4 for cross-checking; the fast fidelity
(``SimulationConfig(fidelity="fast")``) takes one fixed Heun step per interval. Only the
dynamic states (not the audit integrals, which do not feed back) enter the error norm.
"""

# ruff: noqa: F821  (the hook names are bound per architecture by assemble.specialise)

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from .ambient import set_ambient
from .assemble import template
from .interp import lookup1

TEMPLATE_NAMES = (
    "heun_euler_interval",
    "rk4_interval",
    "heun_interval",
    "start_run",
    "run_segment",
    "run_kernel",
)

N_CONTROLLED = L.X_DISTANCE  # states below this index are error-controlled

#: states the solvers integrate, 0 .. N_ACTIVE_STATES - 1: bound per architecture variant by
#: ``specialise`` (``Architecture.n_states``), so states appended for one architecture cost the
#: others nothing; this default integrates them all
N_ACTIVE_STATES = L.N_STATES


@template(inline=True)
def heun_euler_interval(x, u, p, tab, dt, h_try, atol, work, aux, status, k1_ready):
    """Advance ``x`` in place over ``dt``; return the step size to try next.

    ``work`` is a float64[4, N_STATES] scratch array: k1, k2, trial state, spare. With
    ``k1_ready`` the caller has already evaluated the derivative at ``x`` into ``work[0]`` (the
    log did, at the same state and inputs), and it is not evaluated again. Both stages go
    through one call site, where the plant's derivative is inlined (``plant_derivatives_inline``:
    once, not at every site; a compiled call pushes each of its six arrays as seven words).
    """
    rtol = p[L.P_RTOL]
    max_sub = int(p[L.P_MAX_SUBSTEPS])
    k1 = work[0]
    k2 = work[1]
    xt = work[2]
    t = 0.0
    h = h_try if h_try < dt else dt
    n_sub = 0
    need_k1 = not k1_ready
    while t < dt * (1.0 - 1e-12):
        if need_k1:
            at = x
            into = k1
        else:
            if h > dt - t:
                h = dt - t
            for i in range(N_ACTIVE_STATES):
                xt[i] = x[i] + h * k1[i]
            at = xt
            into = k2
        plant_derivatives_inline(at, u, p, tab, into, aux)
        if need_k1:
            need_k1 = False
            continue
        # accept on comparisons alone; the error ratio (divisions) is needed only to grow a
        # step shorter than the interval or to shrink a rejected one
        accept = True
        for i in range(N_CONTROLLED):
            xi = x[i] + 0.5 * h * (k1[i] + k2[i])
            if 0.5 * h * abs(k2[i] - k1[i]) > atol[i] + rtol * abs(xi):
                accept = False
                break
        err = 0.0
        if not accept or h < dt - t:
            for i in range(N_CONTROLLED):
                xi = x[i] + 0.5 * h * (k1[i] + k2[i])
                e = 0.5 * h * abs(k2[i] - k1[i]) / (atol[i] + rtol * abs(xi))
                if e > err:
                    err = e
        n_sub += 1
        if err <= 1.0 or n_sub >= max_sub:
            if n_sub >= max_sub and err > 1.0:
                status[L.S_SUBSTEP_LIMIT] += 1.0
            for i in range(N_ACTIVE_STATES):
                x[i] = x[i] + 0.5 * h * (k1[i] + k2[i])
            t += h
            status[L.S_SOLVER_STEPS] += 1.0
            if h < status[L.S_MIN_STEP]:
                status[L.S_MIN_STEP] = h
            grow = 2.0 if err < 1e-4 else 0.9 / math.sqrt(err)
            if grow > 2.0:
                grow = 2.0
            h = h * grow
            need_k1 = True  # the next substep's first stage, if the interval goes on
        else:
            status[L.S_SOLVER_REJECTIONS] += 1.0
            shrink = 0.9 / math.sqrt(err)
            if shrink < 0.2:
                shrink = 0.2
            h = h * shrink
    return h


@template
def rk4_interval(x, u, p, tab, dt, n_sub, work, aux, status, k1_ready):
    """Advance ``x`` in place over ``dt`` with ``n_sub`` fixed classical RK4 steps (``k1_ready``:
    as :func:`heun_euler_interval`)."""
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    xt = work[4]
    h = dt / n_sub
    for i_sub in range(n_sub):
        if i_sub > 0 or not k1_ready:
            plant_derivatives(x, u, p, tab, k1, aux)
        for i in range(N_ACTIVE_STATES):
            xt[i] = x[i] + 0.5 * h * k1[i]
        plant_derivatives(xt, u, p, tab, k2, aux)
        for i in range(N_ACTIVE_STATES):
            xt[i] = x[i] + 0.5 * h * k2[i]
        plant_derivatives(xt, u, p, tab, k3, aux)
        for i in range(N_ACTIVE_STATES):
            xt[i] = x[i] + h * k3[i]
        plant_derivatives(xt, u, p, tab, k4, aux)
        for i in range(N_ACTIVE_STATES):
            x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        status[L.S_SOLVER_STEPS] += 1.0
    return h


@template(inline=True)
def heun_interval(x, u, p, tab, dt, work, aux, status, k1_ready):
    """Advance ``x`` in place over ``dt`` with one fixed Heun step (explicit trapezoidal
    predictor-corrector, second order, two derivative evaluations): the fast fidelity.

    No error control: stable here because the fast interval (4 ms) is far below the plant's
    shortest time constant (first-order actuator lags of 0.05 s; the locked clutch is solved
    algebraically, not integrated). The audit integrals take the same step. ``k1_ready``: as
    :func:`heun_euler_interval`.
    """
    k1 = work[0]
    k2 = work[1]
    xt = work[2]
    if not k1_ready:
        plant_derivatives(x, u, p, tab, k1, aux)
    for i in range(N_ACTIVE_STATES):
        xt[i] = x[i] + dt * k1[i]
    plant_derivatives(xt, u, p, tab, k2, aux)
    for i in range(N_ACTIVE_STATES):
        x[i] = x[i] + 0.5 * dt * (k1[i] + k2[i])
    status[L.S_SOLVER_STEPS] += 1.0


#: solvers by ``p[P_SOLVER]``
SOLVER_ADAPTIVE = 0
SOLVER_RK4 = 1
SOLVER_HEUN = 2

#: indices of the loop-state array carried between segments of a run
LS_H_TRY = 0  # step size the adaptive solver tries next [s]
LS_ACC = 1  # held accelerator pedal
LS_BRK = 2  # held brake pedal
LS_N_LOGGED = 3  # log rows written
LS_V_REF = 4  # reference speed at the paused step [m/s]
LS_GRADE = 5  # grade at the paused step [rad]
LS_PAUSED = 6  # 1 when paused at a supervisory tick, its driver step done
LS_DONE = 7  # 1 when the run has ended (last step, or a non-finite state)
N_LOOP_STATE = 8

#: rows of the scratch array a segment works in: five solver stages and the algebraic outputs
#: (N_AUX <= N_STATES), allocated once per run by the caller
N_SCRATCH_ROWS = 6
assert L.N_AUX <= L.N_STATES


@template
def start_run(x, p, status, ls):
    """Initialise the counters and the loop state of a run starting at state ``x``."""
    dt = p[L.P_DT_COMM]
    status[L.S_TRACE_MISS_FIRST_T] = -1.0
    status[L.S_MIN_STEP] = dt
    status[L.S_SOC_MIN] = x[L.X_SOC]
    status[L.S_SOC_MAX] = x[L.X_SOC]
    ls[:] = 0.0
    ls[LS_H_TRY] = dt


@template(allocates=True)
def run_kernel(x0, p, tab, n_steps, periods, log_every, atol, log, status, cs, r, u):
    """Simulate ``n_steps`` communication intervals from ``x0`` with the built-in controllers.

    Parameters
    ----------
    x0 : float64[N_STATES]   initial state (copied)
    p : float64[N_PARAMS]    parameters
    tab : float64[:]         all lookup tables, flat (see ``interp``)
    n_steps : int            communication intervals to run
    periods : int64[4]       controller periods in intervals: driver, 1 kHz units, TCU, SCU
    log_every : int          log a row every this many intervals
    atol : float64[N_STATES] absolute tolerances of the adaptive solver
    log : float64[n_rows, N_LOG]  output
    status : float64[N_STATUS]    output counters
    cs, r, u : controller memory, held SCU requests and held actuator commands (in and out)

    Returns
    -------
    x : final state; n_logged : rows written
    """
    x = x0.copy()
    ls = np.zeros(N_LOOP_STATE)
    scratch = np.zeros((N_SCRATCH_ROWS, L.N_STATES))
    start_run(x, p, status, ls)
    run_segment(
        x, p, tab, 0, n_steps, periods, log_every, atol, log, status, cs, r, u, ls, scratch, False
    )
    return x, int(ls[LS_N_LOGGED])


@template
def run_segment(
    x,
    p,
    tab,
    first_step,
    n_steps,
    periods,
    log_every,
    atol,
    log,
    status,
    cs,
    r,
    u,
    ls,
    scratch,
    external_scu,
):
    """Run from communication step ``first_step`` until the end of the run or, with
    ``external_scu``, until the next supervisory tick; returns the step where it stopped.

    With ``external_scu`` the supervisory requests ``r`` come from outside (a user's
    controller): the loop pauses at each SCU tick after the driver has stepped, so the caller
    can read the sensors, compute ``r`` and call again from the returned step. Everything else
    (driver, ECU, MCU, BCU, TCU, plant, events, log) is the same compiled code as the built-in
    path. ``ls`` carries the loop state between calls (``LS_*``).
    """
    dt = p[L.P_DT_COMM]
    work = scratch[:5]
    aux = scratch[5]
    t0c = p[L.P_CYCLE_T0]
    inv_dtc = p[L.P_CYCLE_INV_DT]
    n_drv = periods[0]
    n_loc = periods[1]
    n_tcu = periods[2]
    n_scu = periods[3]
    use_rk4 = p[L.P_SOLVER] > 0.5 and p[L.P_SOLVER] < 1.5
    use_heun = p[L.P_SOLVER] > 1.5
    ambient_varies = p[L.P_AMBIENT_VARIES] > 0.5
    ambient_by_distance = p[L.P_AMBIENT_VARIES] > 1.5
    ambient_x0 = p[L.P_AMBIENT_X0]
    ambient_inv_dx = p[L.P_AMBIENT_INV_DX]
    h_try = ls[LS_H_TRY]
    acc = ls[LS_ACC]
    brk = ls[LS_BRK]
    n_logged = int(ls[LS_N_LOGGED])
    tol = p[L.P_TRACE_TOLERANCE]
    step = first_step
    # phase counters instead of a modulo per controller per step (an integer division each)
    ph_drv = step % n_drv
    ph_loc = step % n_loc
    ph_tcu = step % n_tcu
    ph_scu = step % n_scu
    ph_log = step % log_every
    while step <= n_steps:
        t = step * dt
        if ls[LS_PAUSED] > 0.5 and step == first_step:
            # resumed at a supervisory tick: the driver already stepped; r is the caller's
            ls[LS_PAUSED] = 0.0
            v_ref = ls[LS_V_REF]
            grade = ls[LS_GRADE]
            v = x[L.X_VEHICLE_SPEED]
        else:
            v_ref = lookup1(tab, p, L.T_CYCLE_SPEED, t0c, inv_dtc, t)
            grade = lookup1(tab, p, L.T_CYCLE_GRADE, t0c, inv_dtc, t)
            if grade != u[L.U_GRADE]:  # most cycles are flat: no sin and cos per interval
                u[L.U_GRADE] = grade
                u[L.U_GRADE_SIN] = math.sin(grade)
                u[L.U_GRADE_COS] = math.cos(grade)
            if ambient_varies:  # a cycle file's ambient; else the run's, held from the start
                key = x[L.X_DISTANCE] if ambient_by_distance else t
                temp_k = lookup1(tab, p, L.T_CYCLE_AMBIENT_TEMP, ambient_x0, ambient_inv_dx, key)
                pressure_pa = lookup1(
                    tab, p, L.T_CYCLE_AMBIENT_PRESSURE, ambient_x0, ambient_inv_dx, key
                )
                if temp_k != u[L.U_AMBIENT_TEMP_K] or pressure_pa != u[L.U_AMBIENT_PRESSURE_PA]:
                    set_ambient(u, p, temp_k, pressure_pa)
            v = x[L.X_VEHICLE_SPEED]
            err = v_ref - v
            # --- trace statistics at the communication rate
            if step > 0:
                status[L.S_SUM_SQ_ERROR] += err * err * dt
            if abs(err) > status[L.S_WORST_ERROR]:
                status[L.S_WORST_ERROR] = abs(err)
                status[L.S_WORST_ERROR_T] = t
            if abs(err) > tol:
                status[L.S_TRACE_MISS_STEPS] += 1.0
                if status[L.S_TRACE_MISS_FIRST_T] < 0.0:
                    status[L.S_TRACE_MISS_FIRST_T] = t
            # --- controllers at their own rates
            if ph_drv == 0:
                acc, brk = driver_step(cs, v_ref, v, p, n_drv * dt, tab, t)
            if external_scu and ph_scu == 0:
                ls[LS_PAUSED] = 1.0
                ls[LS_V_REF] = v_ref
                ls[LS_GRADE] = grade
                break
        if ph_scu == 0 and not external_scu:
            supervisor_step(r, cs, x, acc, brk, p, tab, grade, n_scu * dt, status)
        if ph_tcu == 0:
            transmission_step(u, r, p, tab)
        if ph_loc == 0:
            local_step(u, r, cs, x, p, tab, n_loc * dt, status)
        # --- log at the communication point, with the inputs now held; the derivative it
        # needs is the solver's first stage (same state, same inputs), so it is kept for it
        k1_ready = False
        if ph_log == 0:
            plant_derivatives(x, u, p, tab, work[0], aux)
            k1_ready = True
            row = log[n_logged]
            row[L.L_TIME] = t
            row[L.L_REF_SPEED] = v_ref
            row[L.L_VEHICLE_SPEED] = v
            row[L.L_ENGINE_SPEED] = x[L.X_INPUT_SPEED]
            row[L.L_ENGINE_TORQUE] = aux[L.A_ENGINE_TORQUE]
            row[L.L_FUEL_RATE] = aux[L.A_FUEL_RATE]
            row[L.L_FUEL_MASS] = x[L.X_FUEL_MASS]
            row[L.L_RATIO] = x[L.X_RATIO]
            row[L.L_RATIO_CMD] = u[L.U_RATIO]
            row[L.L_CLUTCH] = x[L.X_CLUTCH]
            row[L.L_CLUTCH_LOCKED] = u[L.U_CLUTCH_LOCKED]
            row[L.L_BRAKE_TORQUE] = x[L.X_BRAKE_TORQUE]
            row[L.L_ACC_PEDAL] = acc
            row[L.L_BRK_PEDAL] = brk
            row[L.L_ISA_TORQUE] = x[L.X_ISA_TORQUE]
            row[L.L_ISA_POWER_ELEC] = aux[L.A_ISA_ELEC_POWER]
            row[L.L_BATT_POWER] = aux[L.A_BATTERY_POWER]
            row[L.L_BATT_CURRENT] = aux[L.A_BATTERY_CURRENT]
            row[L.L_BATT_VOLTAGE] = aux[L.A_BATTERY_VOLTAGE]
            row[L.L_SOC] = x[L.X_SOC]
            row[L.L_IVT_LOSS_TORQUE] = aux[L.A_IVT_LOSS]
            row[L.L_OUTPUT_TORQUE] = aux[L.A_CLUTCH_TORQUE]
            row[L.L_WHEEL_POWER_DEMAND] = r[L.R_WHEEL_POWER]
            row[L.L_TARGET_SPEED] = r[L.R_TARGET_SPEED]
            row[L.L_FUEL_ON] = u[L.U_FUEL_ON]
            row[L.L_MODE] = r[L.R_MODE]
            row[L.L_DISTANCE] = x[L.X_DISTANCE]
            row[L.L_THROTTLE] = x[L.X_THROTTLE]
            row[L.L_GEAR] = u[L.U_GEAR]
            row[L.L_TURBINE_SPEED] = x[L.X_TURBINE_SPEED]
            row[L.L_LOCKUP] = x[L.X_CLUTCH] if x[L.X_CLUTCH] < u[L.U_LOCKUP] else u[L.U_LOCKUP]
            row[L.L_MG1_SPEED] = aux[L.A_MG1_SPEED]
            row[L.L_MG1_TORQUE] = x[L.X_MG1_TORQUE]
            row[L.L_MG2_SPEED] = aux[L.A_MG2_SPEED]
            row[L.L_ENGINE_SHAFT_SPEED] = x[L.X_ENGINE_SPEED]
            row[L.L_K0] = x[L.X_K0]
            row[L.L_GEN_TORQUE] = x[L.X_GEN_TORQUE]
            row[L.L_GEN_POWER_ELEC] = aux[L.A_GEN_ELEC_POWER]
            row[L.L_ENGINE_TEMP_C] = x[L.X_ENGINE_TEMP_K] - 273.15
            row[L.L_ENGINE_HEAT] = aux[L.A_ENGINE_HEAT]
            row[L.L_RADIATOR_HEAT] = aux[L.A_RADIATOR_HEAT]
            row[L.L_ENGINE_AMBIENT_HEAT] = aux[L.A_ENGINE_AMBIENT_HEAT]
            row[L.L_HEATER_CORE_HEAT] = aux[L.A_HEATER_CORE_HEAT]
            row[L.L_BATTERY_TEMP_C] = x[L.X_BATTERY_TEMP_K] - 273.15
            row[L.L_CLIMATE_POWER] = u[L.U_CLIMATE_MECH_W] + u[L.U_CLIMATE_ELEC_W]
            row[L.L_AMBIENT_TEMP_C] = u[L.U_AMBIENT_TEMP_K] - 273.15
            n_logged += 1
        if step == n_steps:
            ls[LS_DONE] = 1.0
            break
        if u[L.U_FUEL_ON] < 0.5:
            status[L.S_FUEL_CUT_STEPS] += 1.0
        # --- plant over one communication interval
        if use_heun:
            heun_interval(x, u, p, tab, dt, work, aux, status, k1_ready)
        elif use_rk4:
            n_rk4 = int(p[L.P_MAX_SUBSTEPS])
            rk4_interval(x, u, p, tab, dt, n_rk4, work, aux, status, k1_ready)
        else:
            h_try = heun_euler_interval(x, u, p, tab, dt, h_try, atol, work, aux, status, k1_ready)
        # --- events at the communication point (clutches, clamps at standstill)
        interval_events(x, u, p, tab, aux, work, status)
        if x[L.X_SOC] < status[L.S_SOC_MIN]:
            status[L.S_SOC_MIN] = x[L.X_SOC]
        if x[L.X_SOC] > status[L.S_SOC_MAX]:
            status[L.S_SOC_MAX] = x[L.X_SOC]
        if not np.isfinite(x[L.X_INPUT_SPEED] + x[L.X_VEHICLE_SPEED] + x[L.X_FUEL_MASS]):
            status[L.S_NAN] = 1.0
            status[L.S_NAN_T] = t + dt
            ls[LS_DONE] = 1.0
            break
        step += 1
        ph_drv = ph_drv + 1 if ph_drv + 1 < n_drv else 0
        ph_loc = ph_loc + 1 if ph_loc + 1 < n_loc else 0
        ph_tcu = ph_tcu + 1 if ph_tcu + 1 < n_tcu else 0
        ph_scu = ph_scu + 1 if ph_scu + 1 < n_scu else 0
        ph_log = ph_log + 1 if ph_log + 1 < log_every else 0
    ls[LS_H_TRY] = h_try
    ls[LS_ACC] = acc
    ls[LS_BRK] = brk
    ls[LS_N_LOGGED] = n_logged
    return step


TEMPLATES = tuple(globals()[name] for name in TEMPLATE_NAMES)
