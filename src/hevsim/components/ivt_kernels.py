"""Compiled kernels and packing of the IVT, its clutch and the final drive (paper §3.3,
eqs. 1-4), and the TCU.

The IVT is an ideal CVT with an input-side loss torque:

    w_var = R * w_in                    (1)   variator output speed
    T_in - T_loss = R * T_c             (2)   T_c: torque through the clutch at the IVT output
    T_loss = T_loss(R, |T_c| / T_max(R))  (3), (4)

The clutch sits between the variator and the final drive. Locked, it imposes ``k v = R w_in``
(``k = FD / r_wheel``) and the input shaft and the vehicle have one degree of freedom, well
posed at geared neutral (R = 0: the input spins while the vehicle is held). Slipping, it passes
``T_c = c T_cap sign(slip)`` with the sign held over a communication interval.
"""

from __future__ import annotations

import numpy as np

from ..core import layout as L
from ..core.interp import clip, lookup1, lookup2, lookup2_row, row_cell_line_y, sat_unit
from ..core.jit import inline_kernel, kernel
from .grids import grid_descriptor
from .ivt import IvtLossMap, IvtParams

#: a locked clutch's integration drift is re-imposed once it exceeds this [rad/s]
CLUTCH_DRIFT_RAD_S = 1e-6
#: a clutch slipping slower than this [rad/s at the IVT output] locks if it can hold
CLUTCH_LOCK_SLIP_RAD_S = 2.0

AUDIT_TERMS = (
    ("ivt_loss_j", L.X_E_IVT_LOSS, "IVT loss torque (eqs. 2-4)"),
    ("clutch_loss_j", L.X_E_CLUTCH_LOSS, "clutch slip and engagement"),
    ("final_drive_loss_j", L.X_E_FINAL_DRIVE_LOSS, "final drive (98 %)"),
)

#: states it owns: (index, absolute tolerance); the input shaft is the IVT's input side
STATES = ((L.X_INPUT_SPEED, 1e-3), (L.X_RATIO, 1e-4), (L.X_CLUTCH, 1e-4))
#: log channels it fills
LOG_CHANNELS = (
    "ratio",
    "ratio_command",
    "clutch_engagement",
    "clutch_locked",
    "ivt_loss_torque_n_m",
    "ivt_output_torque_n_m",
)


@inline_kernel
def ivt_max_output_torque(p, tab, ratio):
    """T_max(R) of eq. (4) [N m]."""
    return lookup1(tab, p, L.T_IVT_MAX_OUTPUT, p[L.P_IVT_R0], p[L.P_IVT_INV_DR], ratio)


@kernel
def ivt_loss_at(p, tab, ratio, t_out, w):
    """IVT loss torque [N m] at the input for output torque ``t_out`` [N m] (eqs. 3-4),
    fading to zero as the input stops (no pump drive)."""
    t_max = ivt_max_output_torque(p, tab, ratio)
    loss = lookup2(
        tab,
        p,
        L.T_IVT_LOSS,
        p[L.P_IVT_R0],
        p[L.P_IVT_INV_DR],
        p[L.P_IVT_TN0],
        p[L.P_IVT_INV_DTN],
        ratio,
        abs(t_out) / t_max,
    )
    return loss * sat_unit(w * p[L.P_INV_SPEED_REG_ENGINE])


@inline_kernel
def ivt_shaft_dynamics(x, u, p, tab, dx, t_drive, f_res, fade_w, load_start):
    """Accelerations of the input shaft and the vehicle joined by the IVT and its clutch, under
    the net input-shaft torque ``t_drive`` [N m] and the resisting force ``f_res`` [N]; writes
    the two speed derivatives, the ratio and clutch lags and the driveline's audit terms.
    ``load_start``: |T_c| / T_max(R) where the locked clutch's torque solve starts (the last
    evaluation's: the same map cell nearly always, so one pass).

    Returns (clutch torque at the IVT output [N m], IVT loss torque [N m], slip [rad/s],
    T_max(R) [N m], |T_c| / T_max(R)).
    """
    w = x[L.X_INPUT_SPEED]
    v = x[L.X_VEHICLE_SPEED]
    ratio = x[L.X_RATIO]
    k = p[L.P_FINAL_DRIVE_RATIO] * p[L.P_INV_WHEEL_RADIUS]
    inv_j_in = p[L.P_INV_INPUT_INERTIA]
    inv_m_eq = p[L.P_INV_EQUIVALENT_MASS]
    eta_fd = p[L.P_FINAL_DRIVE_EFFICIENCY]
    t_out_max = ivt_max_output_torque(p, tab, ratio)
    d_ratio = (u[L.U_RATIO] - ratio) * p[L.P_INV_TAU_RATIO]
    if u[L.U_CLUTCH_LOCKED] > 0.5:
        # one division by T_max(R) here, off the solve's chain, instead of two in each pass
        inv_t_out_max = 1.0 / t_out_max
        # one degree of freedom. The loss depends on T_c through |T_c| / T_max (eqs. 3-4); the
        # bilinear map is a line in T_c within a grid cell, so solve the torque balance exactly
        # on the cell's line, moving on to the next cell when the solution leaves it.
        c_r = ratio * inv_j_in
        n0 = d_ratio * w + c_r * t_drive + k * f_res * inv_m_eq
        tn = load_start
        tn_new = tn
        t_c = 0.0
        t_loss = 0.0
        # the ratio half of the map lookup and the cell width are the same in every pass
        k_row, ny, ny_f, fx = lookup2_row(p, L.T_IVT_LOSS, p[L.P_IVT_R0], p[L.P_IVT_INV_DR], ratio)
        tn0 = p[L.P_IVT_TN0]
        inv_dtn = p[L.P_IVT_INV_DTN]
        dtn = 1.0 / inv_dtn
        for _ in range(4):
            loss_0, slope, tn_lo, tn_hi = row_cell_line_y(
                tab, k_row, ny, ny_f, fx, tn0, inv_dtn, dtn, tn
            )
            a0 = loss_0 * fade_w  # loss at tn = 0 on this cell's line
            b0 = slope * fade_w * inv_t_out_max  # loss per N m of |T_c|
            rhs = n0 - c_r * a0
            sign = 1.0 if rhs >= 0.0 else -1.0
            a = eta_fd if sign > 0.0 else 2.0 - eta_fd
            t_c = rhs / (k * k * a * inv_m_eq + ratio * c_r + c_r * b0 * sign)
            t_loss = a0 + b0 * abs(t_c)
            tn_new = abs(t_c) * inv_t_out_max
            if tn_lo - 1e-12 <= tn_new <= tn_hi + 1e-12:
                break
            tn = tn_new
        load = tn_new
    else:
        t_c = clip(x[L.X_CLUTCH], 0.0, 1.0) * p[L.P_CLUTCH_CAPACITY] * u[L.U_SLIP_SIGN]
        t_loss = ivt_loss_at(p, tab, ratio, t_c, w)
        load = load_start
    fd_loss_n_m = (1.0 - eta_fd) * abs(t_c)
    w_out = k * v
    slip = ratio * w - w_out
    dx[L.X_INPUT_SPEED] = (t_drive - t_loss - ratio * t_c) * inv_j_in
    dx[L.X_VEHICLE_SPEED] = (k * (t_c - fd_loss_n_m) - f_res) * inv_m_eq
    dx[L.X_RATIO] = d_ratio
    dx[L.X_CLUTCH] = (u[L.U_CLUTCH] - x[L.X_CLUTCH]) * p[L.P_INV_TAU_CLUTCH]
    dx[L.X_E_IVT_LOSS] = t_loss * w
    # locked, the slip is only integration drift, re-imposed at each communication point
    dx[L.X_E_CLUTCH_LOSS] = t_c * slip if u[L.U_CLUTCH_LOCKED] < 0.5 else 0.0
    dx[L.X_E_FINAL_DRIVE_LOSS] = fd_loss_n_m * w_out
    return t_c, t_loss, slip, t_out_max, load


@kernel
def shaft_kinetic_energy(x, p):
    """Kinetic energy of the input shaft and the vehicle [J]."""
    w = x[L.X_INPUT_SPEED]
    v = x[L.X_VEHICLE_SPEED]
    return 0.5 * p[L.P_INPUT_INERTIA] * w * w + 0.5 * p[L.P_EQUIVALENT_MASS] * v * v


@inline_kernel
def lock_with_momentum(x, p, k, ratio, slip):
    """Impose ``R w_in = k v`` conserving momentum across the clutch; the kinetic energy this
    removes is booked as clutch loss (a perfectly inelastic engagement)."""
    j_in = p[L.P_INPUT_INERTIA]
    m_eq = p[L.P_EQUIVALENT_MASS]
    e_before = shaft_kinetic_energy(x, p)
    impulse = slip / (k * k / m_eq + ratio * ratio / j_in)
    x[L.X_INPUT_SPEED] = x[L.X_INPUT_SPEED] - ratio * impulse / j_in
    x[L.X_VEHICLE_SPEED] = x[L.X_VEHICLE_SPEED] + k * impulse / m_eq
    x[L.X_E_CLUTCH_LOSS] += e_before - shaft_kinetic_energy(x, p)


@inline_kernel
def clutch_lock_state(x, u, p, aux, status):
    """Lock and unlock decisions of the clutch that need no trial derivative: unlock a locked
    clutch whose torque exceeds the capacity, or re-impose its lock against drift. Returns
    (decided, slip, capacity, k)."""
    k = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    ratio = x[L.X_RATIO]
    capacity = x[L.X_CLUTCH] * p[L.P_CLUTCH_CAPACITY]
    if capacity < 0.0:
        capacity = 0.0
    slip = ratio * x[L.X_INPUT_SPEED] - k * x[L.X_VEHICLE_SPEED]
    if u[L.U_CLUTCH_LOCKED] > 0.5:
        t_c = aux[L.A_CLUTCH_TORQUE]
        if abs(t_c) > capacity * 1.02 + 1e-6:
            u[L.U_CLUTCH_LOCKED] = 0.0
            u[L.U_SLIP_SIGN] = 1.0 if t_c > 0.0 else -1.0
            status[L.S_CLUTCH_UNLOCKS] += 1.0
        elif abs(slip) > CLUTCH_DRIFT_RAD_S:
            lock_with_momentum(x, p, k, ratio, slip)
        return True, slip, capacity, k
    if abs(slip) > status[L.S_MAX_SLIP]:
        status[L.S_MAX_SLIP] = abs(slip)
    return False, slip, capacity, k


@inline_kernel
def clutch_lock_finish(x, u, p, status, slip, capacity, k, would_hold):
    """Lock a slipping clutch when its slip changes sign, or when it slips slowly and
    ``would_hold`` (the torque it would carry locked is within its capacity)."""
    new_sign = 1.0 if slip > 0.0 else -1.0
    lock = capacity > 1e-3 and new_sign != u[L.U_SLIP_SIGN]
    if lock or would_hold:
        lock_with_momentum(x, p, k, x[L.X_RATIO], slip)
        u[L.U_CLUTCH_LOCKED] = 1.0
        status[L.S_CLUTCH_LOCKS] += 1.0
    else:
        u[L.U_SLIP_SIGN] = new_sign


@inline_kernel
def clutch_may_stick(u, capacity, slip):
    """True when a slipping clutch is slow enough to try the stick condition (Karnopp)."""
    new_sign = 1.0 if slip > 0.0 else -1.0
    lock = capacity > 1e-3 and new_sign != u[L.U_SLIP_SIGN]
    return not lock and capacity > 1e-3 and abs(slip) < CLUTCH_LOCK_SLIP_RAD_S


@inline_kernel
def tcu_step(u, r, p, tab):
    """Transmission control (8 ms): ratio and clutch commands within the actuator ranges."""
    u[L.U_RATIO] = clip(r[L.R_RATIO], p[L.P_RATIO_MIN], p[L.P_RATIO_MAX])
    u[L.U_CLUTCH] = clip(r[L.R_CLUTCH], 0.0, 1.0)


def pack_ivt(params: IvtParams, ivt_map: IvtLossMap, p: np.ndarray, tables: dict) -> None:
    """The IVT's, clutch's and final drive's slots of ``p`` and their tables."""
    p[L.P_INPUT_INERTIA] += params.input_inertia_kg_m2
    p[L.P_FINAL_DRIVE_RATIO] = params.final_drive_ratio
    p[L.P_FINAL_DRIVE_EFFICIENCY] = params.final_drive_efficiency
    p[L.P_TAU_RATIO] = params.ratio_time_constant_s
    p[L.P_TAU_CLUTCH] = params.clutch_time_constant_s
    p[L.P_CLUTCH_CAPACITY] = params.clutch_capacity_n_m
    p[L.P_IVT_R0], p[L.P_IVT_INV_DR] = grid_descriptor(ivt_map.ratio_grid, "IVT ratio")
    p[L.P_IVT_TN0], p[L.P_IVT_INV_DTN] = grid_descriptor(
        ivt_map.normalised_torque_grid, "IVT normalised torque"
    )
    p[L.P_RATIO_MAX] = params.ratio_max
    p[L.P_RATIO_MIN] = 0.0  # the cycles never reverse; the TCU keeps the ratio forward
    tables[L.T_IVT_LOSS] = ivt_map.loss_torque_n_m
    tables[L.T_IVT_MAX_OUTPUT] = ivt_map.max_output_torque_n_m
