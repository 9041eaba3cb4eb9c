"""Compiled per-step fuel tables of the dynamic-programming bound for the power-split hybrid
(issue 14): for every battery-side electrical power node of every step, the least fuel rate
over the controls, on the run's own packed maps. The SOC recursion over these tables is the
one of :mod:`hevsim.controllers.optimal_kernels` (``dp_backward``, ``dp_forward``).

Backwards, the cycle fixes the ring: its speed ``w_r = k v`` and the torque it must receive,
``T_ring`` (``wheel_output_torque``: road load and acceleration through the final drive at its
efficiency). The controls are the engine's mode and operating point (speed ``w_c`` on a grid
within MG1's speed window and the engine's range, torque on a grid up to full load; or fuel
cut with the carrier dragged; or stopped, the carrier held by the one-way clutch). At steady
state the lever gives MG1 (sun) speed ``w_s = a w_c - b w_r`` and torque ``T_mg1 = -T_c / a``
(``T_c`` the engine's torque less the mesh loss and the mechanical accessory, as the plant
books them), the ring receives ``-b T_mg1`` from it, and MG2 gives the rest,
``T_mg2 = (T_ring + b T_mg1) / G``. Electrical power is ``T w + P_loss(w, T)`` for each machine
from its packed loss map; the friction brakes may take any part of a braking demand (MG2
clipped at its generating envelope).

Not modelled (the bound is optimistic where the plant pays for them): the carrier's and the
sun's inertia (engine-speed changes), engine start energy, the torque lags.
"""

from __future__ import annotations

import numpy as np

from ..components.engine_kernels import (
    accessory_torque,
    fuelled_rate,
    full_load_torque,
    motoring_torque,
)
from ..components.isa_kernels import machine_envelope, machine_loss_power
from ..components.planetary_kernels import (
    P_LEVER_A,
    P_LEVER_B,
    P_MESH_EFFICIENCY,
    P_MG1_MAX_SPEED,
    P_MG2_RATIO,
    mg1_loss_power,
    mg1_torque_window,
)
from ..core import layout as L
from ..core.jit import inline_kernel, kernel
from .optimal_kernels import (
    MODE_FUEL_CUT,
    MODE_FUELLED,
    MODE_OFF,
    chain_point,
    clear_row,
    deposit_segment,
    non_increasing_in_power,
    row_any_finite,
    wheel_output_torque,
)

INF = np.inf

#: decision columns of the power-split tables
D_ENGINE_SPEED = 0  # [rad/s]
D_ENGINE_TORQUE = 1  # [N m]
D_MG1_TORQUE = 2  # [N m]
D_MG2_TORQUE = 3  # [N m]
D_MODE = 4
N_DECISIONS = 5


@inline_kernel
def split_point(p, tab, w_c, w_r, t_c, t_ring, cand, row):
    """Both machines at steady state for carrier speed ``w_c`` and carrier torque ``t_c``
    (after mesh loss and accessory) with the ring at ``w_r`` needing ``t_ring``: writes MG1's
    and MG2's torques into ``cand[row]`` and returns their electrical power [W], or NaN when a
    machine is beyond its envelope."""
    a = p[P_LEVER_A]
    b = p[P_LEVER_B]
    g = p[P_MG2_RATIO]
    w_s = a * w_c - b * w_r
    if abs(w_s) > p[P_MG1_MAX_SPEED] + 1e-9:
        return np.nan
    t_mg1 = -t_c / a
    t1_lo, t1_hi = mg1_torque_window(p, tab, w_s)
    if t_mg1 < t1_lo - 1e-9 or t_mg1 > t1_hi + 1e-9:
        return np.nan
    w_m2 = g * w_r
    t_mg2 = (t_ring + b * t_mg1) / g
    env_mot, env_gen = machine_envelope(p, tab, w_m2)
    if t_mg2 > env_mot:
        return np.nan
    if t_mg2 < -env_gen:
        t_mg2 = -env_gen  # the friction brakes take the rest
    cand[row, D_MG1_TORQUE] = t_mg1
    cand[row, D_MG2_TORQUE] = t_mg2
    p_1 = t_mg1 * w_s + mg1_loss_power(p, tab, w_s, t_mg1)
    p_2 = t_mg2 * w_m2 + machine_loss_power(p, tab, w_m2, t_mg2)
    return p_1 + p_2


@kernel
def split_step_fuel_tables(
    p, tab, v_mean, accel, sin_g, cos_g, w_max_e, n_w, n_t, p0, inv_dp, fuel, dec, effort, cand
):
    """Least fuel rate [kg/s] at each electrical power node (MG1 + MG2) of every step of the
    power-split hybrid, and its decisions (``dec[k, i]``: engine speed, engine torque, MG1
    torque, MG2 torque, mode; see the module docstring); ``w_max_e`` the engine's top speed
    [rad/s]. ``cand`` is scratch [2, N_DECISIONS].
    A step no control can drive is driven at the largest fraction of its demand that is
    feasible (``effort[k]``)."""
    n_steps, n_p = fuel.shape
    a = p[P_LEVER_A]
    b = p[P_LEVER_B]
    eta_mesh = p[P_MESH_EFFICIENCY]
    k_ring = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    idle = p[L.P_IDLE_SPEED]
    w1_max = p[P_MG1_MAX_SPEED]
    for k in range(n_steps):
        w_r = k_ring * v_mean[k]
        t_ring_full = wheel_output_torque(p, v_mean[k], accel[k], sin_g[k], cos_g[k])
        # the carrier speeds MG1's speed window allows
        w_lo = (b * w_r - w1_max) / a
        w_hi = (b * w_r + w1_max) / a
        if w_hi > w_max_e:
            w_hi = w_max_e
        scale = 1.0
        for _attempt in range(40):
            t_ring = t_ring_full * scale if t_ring_full > 0.0 else t_ring_full
            clear_row(fuel, dec, k, D_MODE)
            p_hi = -INF
            # engine stopped: the one-way clutch holds the carrier, MG1 spins free
            pe = split_point(p, tab, 0.0, w_r, 0.0, t_ring, cand, 0)
            if pe == pe:
                cand[0, D_ENGINE_SPEED] = 0.0
                cand[0, D_ENGINE_TORQUE] = 0.0
                cand[0, D_MODE] = MODE_OFF
                p_hi = max(p_hi, pe)
                deposit_segment(fuel, dec, k, p0, inv_dp, pe, pe, 0.0, 0.0, cand)
            w_f_lo = w_lo if w_lo > idle else idle
            for iw in range(n_w):
                if w_hi < w_f_lo:
                    break
                w = w_f_lo + (w_hi - w_f_lo) * iw / (n_w - 1) if n_w > 1 else w_f_lo
                t_acc = accessory_torque(p, w, 1.0)
                # fuel cut: the carrier dragged, MG1 turns it
                t_e = motoring_torque(p, tab, w)
                pe = split_point(p, tab, w, w_r, t_e - (1.0 - eta_mesh) * abs(t_e) - t_acc,
                                 t_ring, cand, 0)  # fmt: skip
                if pe == pe:
                    cand[0, D_ENGINE_SPEED] = w
                    cand[0, D_ENGINE_TORQUE] = t_e
                    cand[0, D_MODE] = MODE_FUEL_CUT
                    p_hi = max(p_hi, pe)
                    deposit_segment(fuel, dec, k, p0, inv_dp, pe, pe, 0.0, 0.0, cand)
                # fuelled: torque from zero to full load, consecutive feasible points joined
                full = full_load_torque(p, tab, w)
                prev_ok = False
                prev_p = prev_f = 0.0
                for it in range(n_t):
                    t_e = full * it / (n_t - 1)
                    pe = split_point(p, tab, w, w_r, eta_mesh * t_e - t_acc, t_ring, cand, 1)
                    if pe != pe:
                        prev_ok = False
                        continue
                    f_e = fuelled_rate(p, tab, w, t_e)
                    cand[1, D_ENGINE_SPEED] = w
                    cand[1, D_ENGINE_TORQUE] = t_e
                    cand[1, D_MODE] = MODE_FUELLED
                    p_hi = max(p_hi, pe)
                    prev_p, prev_f = chain_point(fuel, dec, k, p0, inv_dp, cand, prev_ok,
                                                 prev_p, prev_f, pe, f_e)  # fmt: skip
                    prev_ok = True
            if p_hi > -INF and row_any_finite(fuel, k):
                break
            scale *= 0.95
        effort[k] = scale
        non_increasing_in_power(fuel, dec, k, p0, inv_dp, p_hi)
