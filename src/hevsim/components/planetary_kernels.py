"""Compiled kernels and packing of the planetary gear set of a power-split (issue 14): the
lever's two degrees of freedom, the second machine (MG1) on the sun, and their audit terms.

States: the carrier (engine) speed ``X_INPUT_SPEED`` and the vehicle speed
``X_VEHICLE_SPEED``; the ring turns at ``w_r = k v`` (``k`` = final drive / wheel radius) and
the sun follows from Willis' equation, ``w_s = a w_c - b w_r`` with ``a = (S+R)/S`` and
``b = R/S``. With the sun's inertia ``J_s`` (gear and MG1 rotor), the kinetic energy
``1/2 J_c w_c^2 + 1/2 J_s w_s^2 + 1/2 M v^2`` gives the mass matrix of (w_c, v)::

    | J_c + a^2 J_s     -a b k J_s     | |dw_c/dt|   | T_e - T_mesh + a T_mg1                |
    | -a b k J_s        M + b^2 k^2 J_s| |dv/dt  | = | k (G T_mg2 - b T_mg1 - T_fd) - F_res |

(Lagrange's equations; ``G`` MG2's reduction, ``T_fd`` the final drive's loss torque at the
ring, ``F_res`` the road load and brakes, ``M`` the vehicle's equivalent mass with the ring,
MG2's rotor and the wheels reflected). At steady state the first row gives the lever's torque
balance ``T_mg1 = -T_c S/(S+R)`` and the ring receives ``T_c R/(S+R)``. A one-way clutch on
the carrier (as in the 2016 Prius) stops it turning backwards: at rest it holds, and the
vehicle row alone moves.
"""

from __future__ import annotations

import numpy as np

from ..core import layout as L
from ..core.interp import lookup1, lookup2
from ..core.jit import inline_kernel, kernel
from .grids import grid_descriptor

#: the architecture's parameter slots this component fills (P_ARCH + i)
P_LEVER_A = L.P_ARCH + 0  # (S + R) / S [-]
P_LEVER_B = L.P_ARCH + 1  # R / S [-]
P_MG2_RATIO = L.P_ARCH + 2  # MG2 speed / ring speed [-]
P_SUN_INERTIA = L.P_ARCH + 3  # sun gear and MG1 rotor [kg m2]
P_MESH_EFFICIENCY = L.P_ARCH + 4
P_MG1_W0 = L.P_ARCH + 5
P_MG1_INV_DW = L.P_ARCH + 6
P_MG1_T0 = L.P_ARCH + 7
P_MG1_INV_DT = L.P_ARCH + 8
P_MG1_MAX_TORQUE = L.P_ARCH + 9
P_MG1_MAX_SPEED = L.P_ARCH + 10  # [rad/s]
P_INV_TAU_MG1 = L.P_ARCH + 11  # [1/s]
P_RING_K = L.P_ARCH + 12  # ring speed per vehicle speed [rad/m]

AUDIT_TERMS = (
    ("mg1_loss_j", L.X_E_MG1_LOSS, "MG1 and its inverter"),
    ("planetary_loss_j", L.X_E_PLANETARY_LOSS, "planetary gear meshes"),
    ("mg1_kinetic_j", L.X_E_MG1_KINETIC, "kinetic energy gained by the sun and MG1's rotor"),
)

#: states it owns: (index, absolute tolerance)
STATES = ((L.X_MG1_TORQUE, 0.01),)
#: log channels it fills
LOG_CHANNELS = ("mg1_speed_rad_s", "mg1_torque_n_m", "mg2_speed_rad_s")


@inline_kernel
def sun_speed(p, w_c, w_r):
    """Sun (MG1) speed [rad/s] from Willis' equation."""
    return p[P_LEVER_A] * w_c - p[P_LEVER_B] * w_r


@inline_kernel
def mg1_loss_power(p, tab, w_s, t_mg1):
    """MG1's loss [W] at sun speed ``w_s`` (either sign) and torque ``t_mg1``: its map is
    for positive speed, so the quadrant is taken from the sign of ``T w``."""
    w_abs = abs(w_s)
    t_map = t_mg1 if w_s >= 0.0 else -t_mg1
    if abs(t_mg1) < 0.05 and w_abs < 1.0:
        return 0.0
    return lookup2(
        tab, p, L.T_MG1_LOSS,
        p[P_MG1_W0], p[P_MG1_INV_DW], p[P_MG1_T0], p[P_MG1_INV_DT], w_abs, t_map,
    )  # fmt: skip


@inline_kernel
def mg1_envelope(p, tab, w_s):
    """(motoring, generating) torque magnitudes [N m] of MG1 at sun speed ``w_s``."""
    w_abs = abs(w_s)
    t_mot = lookup1(tab, p, L.T_MG1_MAX_MOTOR, p[P_MG1_W0], p[P_MG1_INV_DW], w_abs)
    t_gen = lookup1(tab, p, L.T_MG1_MAX_GEN, p[P_MG1_W0], p[P_MG1_INV_DW], w_abs)
    return t_mot, t_gen


@inline_kernel
def mg1_torque_window(p, tab, w_s):
    """(min, max) MG1 torque [N m] at sun speed ``w_s``: motoring is ``T w > 0``."""
    t_mot, t_gen = mg1_envelope(p, tab, w_s)
    if w_s >= 0.0:
        return -t_gen, t_mot
    return -t_mot, t_gen


@inline_kernel
def lever_dynamics(x, p, dx, t_carrier, t_mg1, t_ring, f_res):
    """Both degrees of freedom of the lever (the module's mass matrix): ``t_carrier`` [N m]
    on the carrier (engine less mesh loss), ``t_mg1`` on the sun, ``t_ring`` the external
    torque at the ring (MG2 geared, less the final drive's loss), ``f_res`` [N] at the tyres."""
    a = p[P_LEVER_A]
    b = p[P_LEVER_B]
    k = p[P_RING_K]
    j_s = p[P_SUN_INERTIA]
    q_c = t_carrier + a * t_mg1
    q_v = k * (t_ring - b * t_mg1) - f_res
    m11 = p[L.P_INPUT_INERTIA] + a * a * j_s
    m12 = -a * b * k * j_s
    m22 = p[L.P_EQUIVALENT_MASS] + b * b * k * k * j_s
    det = m11 * m22 - m12 * m12
    dw_c = (m22 * q_c - m12 * q_v) / det
    dv = (m11 * q_v - m12 * q_c) / det
    if x[L.X_INPUT_SPEED] <= 0.0 and dw_c < 0.0:
        # the one-way clutch holds the carrier: the vehicle row alone
        dw_c = 0.0
        dv = q_v / m22
    dx[L.X_INPUT_SPEED] = dw_c
    dx[L.X_VEHICLE_SPEED] = dv


@inline_kernel
def mg1_lag_and_audit(x, u, p, dx, t_mg1, p_loss_w):
    """MG1's torque lag and loss."""
    dx[L.X_MG1_TORQUE] = (u[L.U_MG1_TORQUE] - t_mg1) * p[P_INV_TAU_MG1]
    dx[L.X_E_MG1_LOSS] = p_loss_w


@kernel
def record_sun_kinetic_energy(x, p):
    """The sun's and MG1 rotor's kinetic energy, for the audit (set at communication points)."""
    w_s = sun_speed(p, x[L.X_INPUT_SPEED], p[P_RING_K] * x[L.X_VEHICLE_SPEED])
    x[L.X_E_MG1_KINETIC] = 0.5 * p[P_SUN_INERTIA] * w_s * w_s


def pack_planetary(planetary, mg1_params, mg1_map, p: np.ndarray, tables: dict, wheel_radius_m):
    """The lever's slots, MG1's tables, the carrier inertia (added to the engine's)."""
    s = planetary.sun_teeth
    r = planetary.ring_teeth
    p[P_LEVER_A] = (s + r) / s
    p[P_LEVER_B] = r / s
    p[P_MG2_RATIO] = planetary.mg2_reduction_ratio
    p[P_SUN_INERTIA] = planetary.sun_inertia_kg_m2 + mg1_params.inertia_kg_m2
    p[P_MESH_EFFICIENCY] = planetary.mesh_efficiency
    p[P_RING_K] = planetary.final_drive_ratio / wheel_radius_m
    p[L.P_INPUT_INERTIA] += planetary.carrier_inertia_kg_m2
    p[P_MG1_W0], p[P_MG1_INV_DW] = grid_descriptor(mg1_map.speed_grid_rad_s, "MG1 speed")
    p[P_MG1_T0], p[P_MG1_INV_DT] = grid_descriptor(mg1_map.torque_grid_n_m, "MG1 torque")
    p[P_MG1_MAX_TORQUE] = mg1_params.max_torque_n_m
    p[P_MG1_MAX_SPEED] = mg1_map.max_speed_rad_s
    p[P_INV_TAU_MG1] = 1.0 / mg1_params.torque_time_constant_s
    tables[L.T_MG1_LOSS] = mg1_map.loss_power_w
    tables[L.T_MG1_MAX_MOTOR] = mg1_map.max_torque_motoring_n_m
    tables[L.T_MG1_MAX_GEN] = mg1_map.max_torque_generating_n_m
