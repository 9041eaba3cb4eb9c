"""Compiled kernels of the dynamic-programming bound (issue 13): the least fuel any strategy
could burn on a cycle, on the run's own packed maps.

The cycle is taken backwards (the vehicle follows it exactly) at a fixed step ``dt``. At each
step the wheels need the force ``F = m_eq a + F_road(v)`` (at the step's mean speed); the IVT
output torque, the ratio ``R = w_out / w`` and the loss of eqs. (2)-(4) follow for every
candidate engine speed ``w``. What is left to choose at each step:

* ``step_fuel_tables``: for every ISA electrical power ``P_el`` on a grid, the least fuel rate
  over engine speed (ratio), engine/ISA torque split and engine mode (fuelled, fuel cut with
  the engine dragged at or above the ECU's fuel-resume speed, or stopped with the clutch
  open) - the controls of the P1 hybrid; a
  conventional vehicle has one grid point, ``P_el = 0``. Friction brakes may take any part of
  a braking demand, so the table is made non-increasing in ``P_el`` (less regeneration is
  always allowed).
* ``dp_backward``: the SOC is the state; a transition from grid node ``i`` to node ``j`` needs
  the battery terminal power of the internal-resistance model (coulombic efficiency on
  charge), and the cost of the step is the fuel table read at that power less the electrical
  accessory's. Cost-to-go is minimised backwards from the final SOC node.
* ``dp_backward_starts`` (``OptimalSettings.paid_starts``): the engine's state (running or
  stopped) joins the SOC, and a start draws the input shaft's kinetic energy at the start
  speed from the battery: the least a start from rest can cost.

Not modelled, so the bound is optimistic where the forward plant pays for them: the input
shaft's inertia (engine-speed changes), the actuators' lags, engine start energy (beyond that
least cost, and only when paid starts are asked for) and the battery's polarisation lag.
"""

from __future__ import annotations

import numpy as np

from ..components.battery_kernels import battery_power_limits, warm_current
from ..components.body_kernels import road_load_force
from ..components.engine_kernels import fuelled_rate, full_load_torque, motoring_torque
from ..components.isa_kernels import isa_limits, machine_envelope, machine_loss_power
from ..components.ivt_kernels import ivt_loss_at, ivt_max_output_torque
from ..core import layout as L
from ..core.interp import lookup1
from ..core.jit import inline_kernel, kernel

#: engine modes of the decision tables
MODE_OFF = 0  # engine stopped, clutch open (no ISA: it is on the crankshaft)
MODE_FUELLED = 1
MODE_FUEL_CUT = 2  # engine dragged with fuel cut (the ISA drives or regenerates)

INF = np.inf


@kernel
def wheel_output_torque(p, v_mean, accel, sin_g, cos_g):
    """IVT output (clutch) torque [N m] that moves the vehicle at mean speed ``v_mean`` [m/s]
    with acceleration ``accel`` [m/s2]: traction through the final drive at its efficiency,
    braking back through it at ``2 - eta`` (as the plant books it)."""
    k = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    force = p[L.P_EQUIVALENT_MASS] * accel + road_load_force(p, v_mean, sin_g, cos_g)
    eta = p[L.P_FINAL_DRIVE_EFFICIENCY]
    if force >= 0.0:
        return force / (k * eta)
    return force / (k * (2.0 - eta))


@kernel
def _deposit(fuel, dec, k, p0, inv_dp, pa, pb, fa, fb, w, ta, tb, shaft, mode):
    """Write the segment (pa, fa)-(pb, fb) of one candidate curve (ISA torque ``ta`` to ``tb``
    at engine speed ``w``, the engine giving ``shaft`` less the ISA's) into the table nodes it
    covers, where it is below what is there (linear between the ends). ``dec[k, i]`` holds the
    decisions: engine speed, ISA torque, engine torque, mode."""
    n_p = fuel.shape[1]
    if pb < pa:
        pa, pb, fa, fb, ta, tb = pb, pa, fb, fa, tb, ta
    i0 = int(np.ceil((pa - p0) * inv_dp - 1e-9))
    i1 = int(np.floor((pb - p0) * inv_dp + 1e-9))
    if i1 < i0:
        # a point, or a segment between two nodes: its upper node (more electrical power than
        # it needs is allowed: the brakes take the rest), at the segment's lower fuel
        i1 = i0
        if fb < fa:
            pa, fa, ta = pb, fb, tb
        pb, fb, tb = pa, fa, ta
    if i0 < 0:
        i0 = 0
    if i1 > n_p - 1:
        i1 = n_p - 1
    span = pb - pa
    for i in range(i0, i1 + 1):
        pn = p0 + i / inv_dp
        f = 0.0 if span <= 1e-9 else (pn - pa) / span
        if f < 0.0:
            f = 0.0
        elif f > 1.0:
            f = 1.0
        value = fa + f * (fb - fa)
        if value < fuel[k, i]:
            fuel[k, i] = value
            t_isa = ta + f * (tb - ta)
            dec[k, i, 0] = w
            dec[k, i, 1] = t_isa
            dec[k, i, 2] = shaft - t_isa if mode != MODE_FUEL_CUT else shaft
            dec[k, i, 3] = mode


@kernel
def deposit_segment(fuel, dec, k, p0, inv_dp, pa, pb, fa, fb, cand):
    """Write the segment (pa, fa)-(pb, fb) of one candidate curve into the table nodes it
    covers where it is below what is there (linear between the ends); the decisions are
    interpolated between ``cand[0]`` (at ``pa``) and ``cand[1]`` (at ``pb``). A segment between
    two nodes goes to the upper node at its lower fuel (more electrical power than it needs
    is allowed: the brakes take the rest)."""
    n_p = fuel.shape[1]
    n_dec = dec.shape[2]
    lo = 0
    if pb < pa:
        pa, pb, fa, fb = pb, pa, fb, fa
        lo = 1
    hi = 1 - lo
    i0 = int(np.ceil((pa - p0) * inv_dp - 1e-9))
    i1 = int(np.floor((pb - p0) * inv_dp + 1e-9))
    point = False
    if i1 < i0:
        i1 = i0
        point = True
        if fb < fa:
            fa = fb
            lo = hi
    if i0 < 0:
        i0 = 0
    if i1 > n_p - 1:
        i1 = n_p - 1
    span = pb - pa
    for i in range(i0, i1 + 1):
        pn = p0 + i / inv_dp
        f = 0.0 if (span <= 1e-9 or point) else (pn - pa) / span
        if f < 0.0:
            f = 0.0
        elif f > 1.0:
            f = 1.0
        value = fa + f * (fb - fa) if not point else fa
        if value < fuel[k, i]:
            fuel[k, i] = value
            for c in range(n_dec):
                if point:
                    dec[k, i, c] = cand[lo, c]
                else:
                    dec[k, i, c] = cand[lo, c] + f * (cand[hi, c] - cand[lo, c])


@kernel
def non_increasing_in_power(fuel, dec, k, p0, inv_dp, p_hi):
    """More electrical power than a candidate needs is allowed (the brakes take it) up to the
    most any candidate draws: row ``k`` made non-increasing in power, inf above ``p_hi``."""
    n_p = fuel.shape[1]
    best = INF
    for i in range(n_p):
        if p0 + i / inv_dp > p_hi + 0.5 / inv_dp:
            fuel[k, i] = INF
        elif fuel[k, i] < best:
            best = fuel[k, i]
        elif best < INF:
            fuel[k, i] = best
            for c in range(dec.shape[2]):
                dec[k, i, c] = dec[k, i - 1, c]


@inline_kernel
def clear_row(fuel, dec, k, mode_col):
    """Row ``k`` of the tables to infeasible (its mode -1)."""
    for i in range(fuel.shape[1]):
        fuel[k, i] = INF
        dec[k, i, mode_col] = -1.0


@kernel
def chain_point(fuel, dec, k, p0, inv_dp, cand, prev_ok, prev_p, prev_f, pe, f_e):
    """One point (``cand[1]``, power ``pe``, fuel ``f_e``) of a candidate curve swept in
    torque, joined to the previous one (``cand[0]``) when that was feasible; ``cand[0]``
    becomes this point. Returns (its power, its fuel) for the next."""
    n_dec = dec.shape[2]
    if not prev_ok:
        for c in range(n_dec):
            cand[0, c] = cand[1, c]
        prev_p = pe
        prev_f = f_e
    deposit_segment(fuel, dec, k, p0, inv_dp, prev_p, pe, prev_f, f_e, cand)
    for c in range(n_dec):
        cand[0, c] = cand[1, c]
    return pe, f_e


@kernel
def step_fuel_tables(
    p,
    tab,
    v_mean,
    accel,
    sin_g,
    cos_g,
    w_grid,
    n_isa,
    has_isa,
    allow_off,
    p0,
    inv_dp,
    fuel,
    dec,
    effort,
):
    """Least fuel rate [kg/s] at each ISA electrical power node of every step, and the
    decisions that give it (see the module docstring).

    ``fuel`` is [n_steps, n_p], ``dec`` [n_steps, n_p, 4] (engine speed [rad/s], ISA torque
    [N m], engine torque [N m], mode), filled here (``fuel`` inf where infeasible). A step that
    no candidate can drive (beyond the powertrain) is driven at the largest fraction of its
    wheel demand that is feasible; ``effort[k]`` holds that fraction (1 where feasible).
    ``allow_off`` 0 leaves the stopped engine out (the tables of a running engine, for the
    recursion that pays for starts).
    """
    n_steps, n_p = fuel.shape
    k_fd = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    ratio_max = p[L.P_RATIO_MAX]
    idle = p[L.P_IDLE_SPEED]
    p_acc_mech = p[L.P_ACCESSORY_MECH_POWER]
    # a running engine is fuelled below its resume speed (the ECU's rule, ecu_step)
    w_cut = p[L.P_FUEL_RESUME_SPEED]
    n_w = w_grid.shape[0]
    for k in range(n_steps):
        w_out = k_fd * v_mean[k]
        t_c_full = wheel_output_torque(p, v_mean[k], accel[k], sin_g[k], cos_g[k])
        scale = 1.0
        for _attempt in range(40):
            t_c_need = t_c_full * scale if t_c_full > 0.0 else t_c_full
            clear_row(fuel, dec, k, 3)
            p_hi = -INF
            braking = t_c_need <= 0.0
            if braking and has_isa and allow_off:
                # engine stopped, clutch open: the brakes do everything
                p_hi = 0.0
                _deposit(fuel, dec, k, p0, inv_dp, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, MODE_OFF)
            w_lo = w_out / ratio_max
            if w_lo < idle:
                w_lo = idle
            for iw in range(n_w + 2):
                # the lowest feasible speed first (top ratio or idle), the lowest fuel-cut
                # speed, then the grid above them
                if iw == 0:
                    w = w_lo
                elif iw == 1:
                    w = w_cut
                    if w <= w_lo:
                        continue
                else:
                    w = w_grid[iw - 2]
                    if w <= w_lo:
                        continue
                ratio = w_out / w
                t_c = t_c_need
                t_max = ivt_max_output_torque(p, tab, ratio)
                if t_c > t_max:
                    continue
                if t_c < -t_max:
                    t_c = -t_max  # the brakes take the rest
                t_shaft = ratio * t_c + ivt_loss_at(p, tab, ratio, t_c, w) + p_acc_mech / w
                full = full_load_torque(p, tab, w)
                t_mot = motoring_torque(p, tab, w)
                if not has_isa:
                    if braking and t_shaft <= t_mot and w >= w_cut:
                        # the wheels drag the engine with fuel cut, the brakes take the rest
                        f_e, t_e, mode = 0.0, t_mot, MODE_FUEL_CUT
                    else:
                        t_e = t_shaft if t_shaft > 0.0 else 0.0
                        if t_e > full:
                            continue
                        f_e, mode = fuelled_rate(p, tab, w, t_e), MODE_FUELLED
                    _deposit(fuel, dec, k, p0, inv_dp, 0.0, 0.0, f_e, f_e, w, 0.0, 0.0, t_e, mode)
                    p_hi = 0.0
                    continue
                env_mot, env_gen = machine_envelope(p, tab, w)
                # fuel cut: the ISA gives the shaft torque and drags the engine
                t_i = t_shaft - t_mot
                if t_i < -env_gen and braking:
                    t_i = -env_gen
                if -env_gen <= t_i <= env_mot and w >= w_cut:
                    p_el = t_i * w + machine_loss_power(p, tab, w, t_i)
                    p_hi = max(p_hi, p_el)
                    _deposit(fuel, dec, k, p0, inv_dp, p_el, p_el, 0.0, 0.0, w, t_i, t_i, t_mot,
                             MODE_FUEL_CUT)  # fmt: skip
                # fuelled: the ISA torque across what keeps the engine within [0, full load]
                ti_lo = max(t_shaft - full, -env_gen)
                ti_hi = min(t_shaft, env_mot)
                if ti_hi < ti_lo:
                    continue
                prev_p = prev_f = prev_t = 0.0
                for j in range(n_isa):
                    t_i = ti_lo + (ti_hi - ti_lo) * j / (n_isa - 1)
                    f_e = fuelled_rate(p, tab, w, t_shaft - t_i)
                    p_el = t_i * w + machine_loss_power(p, tab, w, t_i)
                    p_hi = max(p_hi, p_el)
                    if j > 0 or ti_hi - ti_lo < 1e-9:
                        if j == 0:
                            prev_p, prev_f, prev_t = p_el, f_e, t_i
                        _deposit(fuel, dec, k, p0, inv_dp, prev_p, p_el, prev_f, f_e, w, prev_t,
                                 t_i, t_shaft, MODE_FUELLED)  # fmt: skip
                    prev_p, prev_f, prev_t = p_el, f_e, t_i
            if p_hi > -INF and row_any_finite(fuel, k):
                break
            scale *= 0.95
        effort[k] = scale
        if has_isa:
            non_increasing_in_power(fuel, dec, k, p0, inv_dp, p_hi)


@kernel
def row_any_finite(fuel, k):
    """True when some node of row ``k`` is finite."""
    for i in range(fuel.shape[1]):
        if fuel[k, i] < INF:
            return True
    return False


@kernel
def soc_change(p, tab, soc, p_batt, dt):
    """SOC change [-] over ``dt`` [s] at battery terminal power ``p_batt`` [W] (negative
    charging) from ``soc``: the smaller root of ``P = (OCV - R I) I``, coulombic efficiency on
    charge, as the plant's ``battery_flows`` books it; NaN beyond the battery's power limits."""
    p_dis, p_chg = battery_power_limits(p, tab, soc, p[L.P_BATT_REF_TEMP_K])
    if p_batt > p_dis + 1e-6 or -p_batt > p_chg + 1e-6:
        return np.nan
    current = warm_current(p, tab, soc, p_batt)[1]
    if current != current:
        return np.nan
    rate = current if current >= 0.0 else current * p[L.P_COULOMBIC_EFFICIENCY]
    return -rate * dt / p[L.P_BATTERY_CAPACITY]


@kernel
def soc_change_table(p, tab, soc0, dsoc_node, p0, dp, p_acc_elec, dt, out):
    """``out[i, n]``: SOC change [-] from SOC node ``i`` (``soc0 + i dsoc_node``) when the ISA
    draws the power of node ``n`` (``p0 + n dp``) [W] and the accessory its own."""
    n_soc, n_p = out.shape
    for i in range(n_soc):
        soc = soc0 + i * dsoc_node
        for n in range(n_p):
            out[i, n] = soc_change(p, tab, soc, p0 + n * dp + p_acc_elec, dt)


@inline_kernel
def interp_cost(cost, k, soc0, inv_ds, soc):
    """Cost-to-go of step ``k`` at ``soc`` (linear between nodes; inf off the grid or next to
    an infeasible node)."""
    n = cost.shape[1]
    s = (soc - soc0) * inv_ds
    if s < -1e-9 or s > n - 1 + 1e-9:
        return INF
    i = int(s)
    if i > n - 2:
        i = n - 2
    if i < 0:
        i = 0
    f = s - i
    a = cost[k, i]
    b = cost[k, i + 1]
    if f <= 1e-9:
        return a
    if f >= 1.0 - 1e-9:
        return b
    if a == INF or b == INF:
        return INF
    return a + f * (b - a)


@kernel
def dp_backward(fuel, dsoc_tab, soc0, ds, dt, cost):
    """Backward recursion on the SOC grid: ``cost[k, i]`` [kg], the least fuel from node ``i``
    at step ``k`` to the end (``cost[n_steps]`` holds the final cost: 0 where the final SOC
    is allowed, inf elsewhere); the control is the ISA power node, the next SOC is read
    between nodes."""
    n_steps, n_p = fuel.shape
    n_soc = cost.shape[1]
    inv_ds = 1.0 / ds
    for k in range(n_steps - 1, -1, -1):
        for i in range(n_soc):
            soc = soc0 + i * ds
            best = INF
            for n in range(n_p):
                f = fuel[k, n]
                if f == INF:
                    continue
                d = dsoc_tab[i, n]
                if d != d:
                    continue
                c = f * dt + interp_cost(cost, k + 1, soc0, inv_ds, soc + d)
                if c < best:
                    best = c
            cost[k, i] = best


@kernel
def dp_forward(p, tab, fuel, cost, soc0, ds, p0, dp, p_acc_elec, dt, soc_start, soc, node):
    """The optimal trajectory read forwards from the cost-to-go: at each step, from the SOC
    reached (between nodes), the ISA power node of least fuel plus cost-to-go; fills ``soc``
    [n_steps + 1] and ``node`` [n_steps]. Returns False if some step had no feasible
    control."""
    n_steps, n_p = fuel.shape
    inv_ds = 1.0 / ds
    soc[0] = soc_start
    ok = True
    for k in range(n_steps):
        best = INF
        best_n = -1
        best_d = 0.0
        for n in range(n_p):
            f = fuel[k, n]
            if f == INF:
                continue
            d = soc_change(p, tab, soc[k], p0 + n * dp + p_acc_elec, dt)
            if d != d:
                continue
            c = f * dt + interp_cost(cost, k + 1, soc0, inv_ds, soc[k] + d)
            if c < best:
                best = c
                best_n = n
                best_d = d
        if best_n < 0:
            ok = False
            best_n = 0
        node[k] = best_n
        soc[k + 1] = soc[k] + best_d
    return ok


@kernel
def bev_backward(p, tab, v_mean, accel, sin_g, cos_g, soc0, dt, soc, t_m, p_el, p_batt):
    """A battery-electric vehicle taken backwards (no freedom): machine torque [N m] from the
    wheel demand through the reduction (regeneration within the envelope, the battery's power
    limits and the vehicle file's regeneration power ``p[P_ARCH]``), electrical power [W] from
    the loss map, battery power [W] with the accessory, SOC from the internal-resistance model."""
    k = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    eta = p[L.P_FINAL_DRIVE_EFFICIENCY]
    cap = p[L.P_BATTERY_CAPACITY]
    eta_c = p[L.P_COULOMBIC_EFFICIENCY]
    soc[0] = soc0
    for i in range(v_mean.shape[0]):
        w = k * v_mean[i]
        t = wheel_output_torque(p, v_mean[i], accel[i], sin_g[i], cos_g[i])
        if t < 0.0:
            p_dis, p_chg = battery_power_limits(p, tab, soc[i], p[L.P_BATT_REF_TEMP_K])
            t_lo, t_hi = isa_limits(p, tab, w, p_dis, p_chg)
            if w > 1e-6:
                t_cap = p[L.P_ARCH] / (w * (2.0 - eta))
                if t_lo < -t_cap:
                    t_lo = -t_cap
            else:
                t_lo = 0.0
            if t < t_lo:
                t = t_lo  # the friction brakes take the rest
        t_m[i] = t
        p_el[i] = t * w + machine_loss_power(p, tab, w, t)
        pb = p_el[i] + p[L.P_ACCESSORY_ELEC_POWER]
        p_batt[i] = pb
        ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc[i])
        if pb >= 0.0:
            r = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc[i])
        else:
            r = lookup1(tab, p, L.T_BATTERY_R_CHG, p[L.P_SOC0], p[L.P_INV_DSOC], soc[i])
        disc = ocv * ocv - 4.0 * r * pb
        if disc < 0.0:
            disc = 0.0
        current = (ocv - np.sqrt(disc)) / (2.0 * r)
        rate = current if current >= 0.0 else current * eta_c
        soc[i + 1] = soc[i] - rate * dt / cap


@inline_kernel
def next_cost(cost_a, cost_b, k, soc0, inv_ds, soc):
    """The lesser cost-to-go of two engine states at step ``k`` and ``soc``."""
    a = interp_cost(cost_a, k, soc0, inv_ds, soc)
    b = interp_cost(cost_b, k, soc0, inv_ds, soc)
    return a if a < b else b


@kernel
def dp_backward_starts(fuel, fuel_off, dsoc_tab, shift, soc0, ds, dt, on, off, start):
    """The recursion of :func:`dp_backward` with the engine's state beside the SOC, so that a
    start costs what cranking draws from the battery: ``on[k, i]``, ``off[k, i]`` and
    ``start[k, i]`` [kg] are the least fuel to the end from SOC node ``i`` with the engine
    running through step ``k`` (the tables ``fuel``), stopped through it (``fuel_off``: inf
    where the engine cannot be stopped), or started at its beginning (as running, the battery
    drawing ``shift`` power nodes more). Stopping is free; a running engine goes on running or
    stops, a stopped one stays stopped or starts."""
    n_steps, n_p = fuel.shape
    n_soc = on.shape[1]
    inv_ds = 1.0 / ds
    for k in range(n_steps - 1, -1, -1):
        for i in range(n_soc):
            soc = soc0 + i * ds
            best_on = INF
            best_start = INF
            best_off = INF
            for n in range(n_p):
                f = fuel[k, n]
                if f < INF:
                    d = dsoc_tab[i, n]
                    if d == d:
                        c = f * dt + next_cost(on, off, k + 1, soc0, inv_ds, soc + d)
                        if c < best_on:
                            best_on = c
                    if n + shift < n_p:
                        d = dsoc_tab[i, n + shift]
                        if d == d:
                            c = f * dt + next_cost(on, off, k + 1, soc0, inv_ds, soc + d)
                            if c < best_start:
                                best_start = c
                f = fuel_off[k, n]
                if f < INF:
                    d = dsoc_tab[i, n]
                    if d == d:
                        c = f * dt + next_cost(off, start, k + 1, soc0, inv_ds, soc + d)
                        if c < best_off:
                            best_off = c
            on[k, i] = best_on
            start[k, i] = best_start
            off[k, i] = best_off


@kernel
def dp_forward_starts(
    p,
    tab,
    fuel,
    fuel_off,
    on,
    off,
    start,
    soc0,
    ds,
    p0,
    dp,
    p_acc_elec,
    e_start,
    dt,
    soc_start,
    soc,
    node,
    state,
):
    """The optimal trajectory of :func:`dp_backward_starts` read forwards: fills ``soc``
    [n_steps + 1], ``node`` [n_steps] (the power node of the table in use) and ``state``
    [n_steps] (0 stopped, 1 running, 2 started at the step's beginning, its crank energy
    ``e_start`` [J] drawn in the step). The engine's state before the first step is free.
    Returns False if some step had no feasible control."""
    n_steps, n_p = fuel.shape
    inv_ds = 1.0 / ds
    soc[0] = soc_start
    ok = True
    running = interp_cost(on, 0, soc0, inv_ds, soc_start) <= interp_cost(
        off, 0, soc0, inv_ds, soc_start
    )
    for k in range(n_steps):
        best = INF
        best_n = 0
        best_d = 0.0
        best_state = 1 if running else 2
        extra = 0.0 if running else e_start / dt
        for n in range(n_p):
            f = fuel[k, n]
            if f < INF:
                d = soc_change(p, tab, soc[k], p0 + n * dp + p_acc_elec + extra, dt)
                if d == d:
                    c = f * dt + next_cost(on, off, k + 1, soc0, inv_ds, soc[k] + d)
                    if c < best:
                        best = c
                        best_n = n
                        best_d = d
                        best_state = 1 if running else 2
            f = fuel_off[k, n]
            if f < INF:
                d = soc_change(p, tab, soc[k], p0 + n * dp + p_acc_elec, dt)
                if d == d:
                    c = f * dt + next_cost(off, start, k + 1, soc0, inv_ds, soc[k] + d)
                    if c < best:
                        best = c
                        best_n = n
                        best_d = d
                        best_state = 0
        if best == INF:
            ok = False
        node[k] = best_n
        state[k] = best_state
        running = best_state != 0
        soc[k + 1] = soc[k] + best_d
    return ok
