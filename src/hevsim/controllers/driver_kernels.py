"""Compiled kernel and packing of the driver (paper §5.1, Table 6): two PID loops on the speed
error in **km/h**; the accelerator pedal (0..1) asks for that fraction of the wheel torque the
powertrain can give at this speed, the brake pedal (0..1) for that fraction of the maximum
brake torque. With a look-ahead (``P_DRV_LOOK_AHEAD`` > 0) a feed-forward of the wheel torque
the trace asks over the next ``look_ahead_s`` is added to both loops (docs/driver.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..components.body_kernels import road_load_force
from ..core import layout as L
from ..core.interp import clip, lookup1
from ..core.jit import inline_kernel, kernel
from .driver import DriverParams

#: where the driver's foot is (``cs[C_DRV_FOOT]``): coasting after the brake (or at the start),
#: on the accelerator, on the brake, coasting after the accelerator
FOOT_COAST = 0.0
FOOT_ACCELERATOR = 1.0
FOOT_BRAKE = 2.0
FOOT_COAST_AFTER_ACCELERATOR = 3.0


@kernel
def next_foot(foot, u_acc, band):
    """Where the foot goes for accelerator-loop output ``u_acc`` [-] and coast band ``band``.

    The accelerator is pressed when the loop asks for more than zero; the brake only when it
    asks for less than ``-band``, and the foot then stays on the brake until the loop asks to
    drive again. In between both pedals are released (coasting): a small negative error is
    left to the road load and the overrun, not dabbed away with the brake.
    """
    if u_acc > 0.0:
        return FOOT_ACCELERATOR
    if foot == FOOT_BRAKE or u_acc < -band:
        return FOOT_BRAKE
    if foot == FOOT_ACCELERATOR or foot == FOOT_COAST_AFTER_ACCELERATOR:
        return FOOT_COAST_AFTER_ACCELERATOR
    return FOOT_COAST


@inline_kernel
def feedforward_torque_n_m(v_ref, p, tab, t):
    """Wheel torque [N m] the trace asks over the next ``P_DRV_LOOK_AHEAD`` seconds.

    ``T_ff = r_w (m_eq (v_ref(t + T_a) - v_ref(t)) / T_a + F_road(v_ref(t + T_a)))``: the
    body's inertial force for the trace's mean acceleration over the preview, plus its road
    load (rolling, aerodynamic, grade) at the speed it will reach, at the test mass.
    """
    t_a = p[L.P_DRV_LOOK_AHEAD]
    t0c = p[L.P_CYCLE_T0]
    inv_dtc = p[L.P_CYCLE_INV_DT]
    v_ahead = lookup1(tab, p, L.T_CYCLE_SPEED, t0c, inv_dtc, t + t_a)
    grade = lookup1(tab, p, L.T_CYCLE_GRADE, t0c, inv_dtc, t + t_a)
    f_road = road_load_force(p, v_ahead, math.sin(grade), math.cos(grade))
    f_inertia = p[L.P_EQUIVALENT_MASS] * (v_ahead - v_ref) / t_a
    return (f_inertia + f_road) * p[L.P_WHEEL_RADIUS]


@inline_kernel
def driver_step(cs, v_ref, v, p, dt, tab, t):
    """One tick of the PID driver at time ``t`` [s]; returns (accelerator, brake) pedals in 0..1.

    The pedals never act together, and a coast band of width ``P_DRV_COAST_BAND`` separates
    them (:func:`next_foot`). Each time the foot moves from the accelerator to the brake
    ``cs[C_DRV_SWITCHES]`` counts one. With a look-ahead the feed-forward torque
    (:func:`feedforward_torque_n_m`) is added to the accelerator loop as a fraction of the
    wheel torque the powertrain can give at this speed, and taken from the brake loop as a
    fraction of the maximum brake torque; without one (the paper's driver) nothing is added.
    """
    ff_acc = 0.0
    ff_brk = 0.0
    look_ahead = p[L.P_DRV_LOOK_AHEAD] > 0.0
    if look_ahead:
        t_ff = feedforward_torque_n_m(v_ref, p, tab, t)
        t_max = lookup1(tab, p, L.T_MAX_WHEEL_TORQUE, p[L.P_V_GRID0], p[L.P_V_INV_DV], v)
        ff_acc = t_ff / max(t_max, 1.0)
        ff_brk = -t_ff / max(p[L.P_BRAKE_MAX_TORQUE], 1.0)
    v_pid = v_ref
    if p[L.P_DRV_REFERENCE_LEAD] > 0.0:
        v_lead = lookup1(
            tab,
            p,
            L.T_CYCLE_SPEED,
            p[L.P_CYCLE_T0],
            p[L.P_CYCLE_INV_DT],
            t + p[L.P_DRV_REFERENCE_LEAD],
        )
        if v_lead > v_ref:
            v_pid = v_lead
    # the filter's constants first: their divisions need no state, so they run beside the
    # error's arithmetic instead of after it (two divisions off the tick's critical path)
    inv_dt = 1.0 / dt
    filter_gain = dt / (p[L.P_DRV_DERIV_TAU] + dt)
    error_km_h = (v_pid - v) * 3.6
    d_raw = (error_km_h - cs[L.C_DRV_E_PREV]) * inv_dt
    cs[L.C_DRV_E_PREV] = error_km_h
    cs[L.C_DRV_E_FILT] += (d_raw - cs[L.C_DRV_E_FILT]) * filter_gain
    d_err = cs[L.C_DRV_E_FILT]

    u_pi = p[L.P_DRV_KP_ACC] * error_km_h + cs[L.C_DRV_I_ACC]
    if look_ahead:
        u_pi += ff_acc
    u_acc = u_pi + p[L.P_DRV_KD_ACC] * d_err
    acc = 0.0
    brk = 0.0
    foot = cs[L.C_DRV_FOOT]
    # standing still with the cycle at rest: the foot holds the car on the brake
    hold = v_ref <= 1e-3 and v < 0.5
    new_foot = FOOT_BRAKE if hold else next_foot(foot, u_pi, p[L.P_DRV_COAST_BAND])
    if new_foot == FOOT_BRAKE and foot != FOOT_BRAKE:
        if foot == FOOT_ACCELERATOR or foot == FOOT_COAST_AFTER_ACCELERATOR:
            cs[L.C_DRV_SWITCHES] += 1.0
        cs[L.C_DRV_I_BRK] = 0.0  # each brake application starts from its own integrator
    if new_foot == FOOT_ACCELERATOR:
        acc = clip(u_acc, 0.0, 1.0)
        # conditional integration: no wind-up while the pedal is on its stop
        if not (u_acc >= 1.0 and error_km_h > 0.0):
            cs[L.C_DRV_I_ACC] += p[L.P_DRV_KI_ACC] * error_km_h * dt
    else:
        if new_foot == FOOT_BRAKE:
            u_brk = -p[L.P_DRV_KP_BRK] * error_km_h + cs[L.C_DRV_I_BRK] - p[L.P_DRV_KD_BRK] * d_err
            if look_ahead:
                u_brk += ff_brk
            brk = clip(u_brk, 0.0, 1.0)
            if not (u_brk >= 1.0 and error_km_h < 0.0):
                cs[L.C_DRV_I_BRK] -= p[L.P_DRV_KI_BRK] * error_km_h * dt
        # the accelerator loop keeps integrating (clamped at 0), ready for the next press
        cs[L.C_DRV_I_ACC] += p[L.P_DRV_KI_ACC] * error_km_h * dt
    cs[L.C_DRV_I_ACC] = clip(cs[L.C_DRV_I_ACC], 0.0, 1.0)
    cs[L.C_DRV_I_BRK] = clip(cs[L.C_DRV_I_BRK], 0.0, 1.0)
    # the foot presses the brake at a limited rate: no derivative kick the blending cannot follow
    brk_max = cs[L.C_BRK_PEDAL] + p[L.P_DRV_BRAKE_RATE] * dt
    if brk > brk_max:
        brk = brk_max
    if hold:
        cs[L.C_DRV_I_ACC] = 0.0
        if brk < p[L.P_DRV_HOLD_BRAKE]:
            brk = p[L.P_DRV_HOLD_BRAKE]
    cs[L.C_DRV_FOOT] = new_foot
    cs[L.C_ACC_PEDAL] = acc
    cs[L.C_BRK_PEDAL] = brk
    return acc, brk


def pack_driver(params: DriverParams, p: np.ndarray) -> None:
    """The driver's slots of ``p``."""
    p[L.P_DRV_KP_ACC] = params.kp_accelerator
    p[L.P_DRV_KI_ACC] = params.ki_accelerator
    p[L.P_DRV_KD_ACC] = params.kd_accelerator
    p[L.P_DRV_KP_BRK] = params.kp_brake
    p[L.P_DRV_KI_BRK] = params.ki_brake
    p[L.P_DRV_KD_BRK] = params.kd_brake
    p[L.P_DRV_DERIV_TAU] = params.derivative_filter_s
    p[L.P_DRV_HOLD_BRAKE] = params.hold_brake_pedal
    p[L.P_DRV_COAST_BAND] = params.coast_band
    p[L.P_DRV_BRAKE_RATE] = params.brake_pedal_rate_per_s
    p[L.P_DRV_LOOK_AHEAD] = params.look_ahead_s
    p[L.P_DRV_REFERENCE_LEAD] = params.reference_lead_s
