"""Compiled kernels and packing of the disconnect clutch K0 of a P2 hybrid (see
:mod:`hevsim.components.k0_clutch`).

Two shafts: the engine (``X_ENGINE_SPEED``, inertia ``J_e``) and the machine with the
converter's impeller (``X_INPUT_SPEED``, ``J_m``). Locked (``U_CLUTCH_LOCKED``), they turn as
one: the shaft's acceleration is the machine shaft's alone scaled by ``J_m / (J_m + J_e)`` and
K0 passes ``T_e - J_e dw/dt``. Slipping, it passes ``c T_cap s`` with ``s`` the slip's sign
held over the interval (Karnopp's model with the decisions at communication points, as the
IVT clutch). Locking conserves angular momentum; the kinetic energy this removes is booked as
K0 loss, beside the slip loss ``T_K0 (w_e - w_m)``.
"""

from __future__ import annotations

import numpy as np

from ..core import layout as L
from ..core.interp import clip
from ..core.jit import inline_kernel
from ..units import RAD_S_PER_RPM
from .k0_clutch import K0ClutchParams

#: the K0's parameter slots (after the automatic's, its SCU's, the launch clutch's: P_ARCH + 19 ..)
P_K0_CAPACITY = L.P_ARCH + 19  # [N m]
P_K0_INV_TAU = L.P_ARCH + 20  # [1/s]
P_K0_START_TORQUE = L.P_ARCH + 21  # [N m]
P_K0_LOCK_SLIP = L.P_ARCH + 22  # [rad/s]
P_ENGINE_INERTIA = L.P_ARCH + 23  # [kg m2]
P_INV_ENGINE_INERTIA = L.P_ARCH + 24  # [1/(kg m2)]
P_K0_SHARE = L.P_ARCH + 25  # J_m / (J_m + J_e) [-]

#: below this engagement the clutch is open: it passes nothing and cannot lock [-]
K0_OPEN = 0.02

AUDIT_TERMS = (
    ("k0_clutch_loss_j", L.X_E_K0_LOSS, "disconnect clutch K0 slip and lock-up"),
    ("engine_kinetic_j", L.X_E_ENGINE_KINETIC, "kinetic energy gained by the engine shaft"),
)
#: states it owns: (index, absolute tolerance)
STATES = ((L.X_K0, 1e-4), (L.X_ENGINE_SPEED, 1e-3))
#: log channels it fills
LOG_CHANNELS = ("engine_shaft_speed_rad_s", "k0_engagement", "clutch_locked")


@inline_kernel
def k0_slip_torque(x, u, p):
    """Torque [N m] a slipping K0 passes from the engine to the machine shaft."""
    c = x[L.X_K0]
    if c <= K0_OPEN:
        return 0.0
    return clip(c, 0.0, 1.0) * p[P_K0_CAPACITY] * u[L.U_K0_SIGN]


@inline_kernel
def k0_two_shafts(x, u, p, dx, t_engine_net, t_k0_slip):
    """The engine shaft's derivative and K0's torque [N m], once the machine shaft's own
    derivative is in ``dx`` (computed with the K0 torque ``t_k0_slip`` when slipping, with
    the engine's net torque when locked); writes K0's lag and slip loss."""
    if u[L.U_CLUTCH_LOCKED] > 0.5:
        dw = dx[L.X_INPUT_SPEED] * p[P_K0_SHARE]
        dx[L.X_INPUT_SPEED] = dw
        dx[L.X_ENGINE_SPEED] = dw
        t_k0 = t_engine_net - p[P_ENGINE_INERTIA] * dw
        dx[L.X_E_K0_LOSS] = 0.0
    else:
        t_k0 = t_k0_slip
        dx[L.X_ENGINE_SPEED] = (t_engine_net - t_k0) * p[P_INV_ENGINE_INERTIA]
        dx[L.X_E_K0_LOSS] = t_k0 * (x[L.X_ENGINE_SPEED] - x[L.X_INPUT_SPEED])
    dx[L.X_K0] = (u[L.U_K0] - x[L.X_K0]) * p[P_K0_INV_TAU]
    return t_k0


@inline_kernel
def k0_lock(x, p):
    """Join the two shafts at their common speed, conserving angular momentum; the kinetic
    energy this removes is K0 loss."""
    j_e = p[P_ENGINE_INERTIA]
    j_m = p[L.P_INPUT_INERTIA]
    w_e = x[L.X_ENGINE_SPEED]
    w_m = x[L.X_INPUT_SPEED]
    w = (j_e * w_e + j_m * w_m) / (j_e + j_m)
    x[L.X_E_K0_LOSS] += 0.5 * j_e * w_e * w_e + 0.5 * j_m * w_m * w_m - 0.5 * (j_e + j_m) * w * w
    x[L.X_ENGINE_SPEED] = w
    x[L.X_INPUT_SPEED] = w


@inline_kernel
def k0_lock_candidate(x, u, p):
    """At a communication point, a slipping K0 that may lock: engaged, and its slip below
    the lock band or reversed against the held sign."""
    if u[L.U_CLUTCH_LOCKED] > 0.5 or x[L.X_K0] <= K0_OPEN:
        return False
    slip = x[L.X_ENGINE_SPEED] - x[L.X_INPUT_SPEED]
    return abs(slip) < p[P_K0_LOCK_SLIP] or slip * u[L.U_K0_SIGN] <= 0.0


@inline_kernel
def k0_events_after(x, u, p, aux, status, tried_lock, holds):
    """The rest of K0's events at a communication point: a tried lock that holds joins the
    shafts; a locked K0 whose torque exceeds what its engagement allows (or that is opening)
    slips; a slipping one holds the sign of its slip; the engine shaft stops at rest and its
    kinetic energy is recorded for the audit."""
    cap = clip(x[L.X_K0], 0.0, 1.0) * p[P_K0_CAPACITY]
    if tried_lock:
        if holds:
            u[L.U_CLUTCH_LOCKED] = 1.0
            k0_lock(x, p)
            status[L.S_CLUTCH_LOCKS] += 1.0
        else:
            u[L.U_CLUTCH_LOCKED] = 0.0
    elif u[L.U_CLUTCH_LOCKED] > 0.5:
        t_k0 = aux[L.A_K0_TORQUE]
        if x[L.X_K0] <= K0_OPEN or abs(t_k0) > cap:
            u[L.U_CLUTCH_LOCKED] = 0.0
            u[L.U_K0_SIGN] = 1.0 if t_k0 >= 0.0 else -1.0
            status[L.S_CLUTCH_UNLOCKS] += 1.0
    if u[L.U_CLUTCH_LOCKED] < 0.5:
        slip = x[L.X_ENGINE_SPEED] - x[L.X_INPUT_SPEED]
        if slip != 0.0:
            u[L.U_K0_SIGN] = 1.0 if slip > 0.0 else -1.0
    if x[L.X_ENGINE_SPEED] < 0.0:
        w = x[L.X_ENGINE_SPEED]
        x[L.X_E_ENGINE_LOSS] += 0.5 * p[P_ENGINE_INERTIA] * w * w
        x[L.X_ENGINE_SPEED] = 0.0
    w_e = x[L.X_ENGINE_SPEED]
    x[L.X_E_ENGINE_KINETIC] = 0.5 * p[P_ENGINE_INERTIA] * w_e * w_e


def pack_k0(params: K0ClutchParams, engine_inertia_kg_m2: float, p: np.ndarray) -> None:
    """K0's slots of ``p``, with the engine's inertia on its own shaft (the machine shaft's
    ``P_INPUT_INERTIA`` must be complete: call after the machine and the converter)."""
    p[P_K0_CAPACITY] = params.capacity_n_m
    p[P_K0_INV_TAU] = 1.0 / params.time_constant_s
    p[P_K0_START_TORQUE] = params.start_torque_n_m
    p[P_K0_LOCK_SLIP] = params.lock_slip_rpm * RAD_S_PER_RPM
    p[P_ENGINE_INERTIA] = engine_inertia_kg_m2
    p[P_INV_ENGINE_INERTIA] = 1.0 / engine_inertia_kg_m2
    p[P_K0_SHARE] = p[L.P_INPUT_INERTIA] / (p[L.P_INPUT_INERTIA] + engine_inertia_kg_m2)
