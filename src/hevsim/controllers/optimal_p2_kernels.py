"""Compiled per-step fuel tables of the dynamic-programming bound for the P2 hybrid with a
stepped automatic (issue 14): for every machine electrical-power node of every step, the least
fuel rate over gear, engine mode and engine/machine torque split, on the run's own packed
maps. The SOC recursion over them is :mod:`hevsim.controllers.optimal_kernels`'.

Backwards, the cycle fixes the gearbox output torque (``wheel_output_torque``). In each gear
feasible at the step's speed the machine shaft turns at ``w = g k v``; the converter is taken
locked (**assumption: the bound ignores converter slip**, so it launches with the shaft at the
wheels' speed and pays no converter loss), the gearbox's input torque follows from its output
through the gear's load efficiency and spin loss as the plant books them (``gearbox_loss``).
Controls: K0 open with the engine stopped (electric: the machine gives the shaft torque), or
K0 closed with the engine fuel-cut (dragged at the shaft's speed) or fuelled at a torque on a
grid up to full load, the machine giving the rest. The friction brakes may take any part of a
braking demand (the machine clipped at its generating envelope).

Not modelled (the bound is optimistic where the plant pays for them): the rotating inertias
of the engine, machine and turbine, converter slip, shift and engine-start losses.
"""

from __future__ import annotations

import numpy as np

from ..components.automatic_kernels import P_N_GEARS, gear_efficiency, gear_ratio, gearbox_loss
from ..components.engine_kernels import (
    accessory_torque,
    fuelled_rate,
    full_load_torque,
    motoring_torque,
)
from ..components.isa_kernels import machine_envelope, machine_loss_power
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

#: decision columns of the P2 tables
D_GEAR = 0
D_SHAFT_SPEED = 1  # machine (and, K0 closed, engine) speed [rad/s]
D_ENGINE_TORQUE = 2  # [N m]
D_MACHINE_TORQUE = 3  # [N m]
D_MODE = 4
N_DECISIONS = 5


@inline_kernel
def gearbox_input_torque(p, tab, gear, w_t, t_out):
    """Gearbox input torque [N m] that gives output torque ``t_out`` in gear ``gear`` at input
    speed ``w_t``: the inverse of ``gearbox_loss`` (spin drag, load loss on |T_in|)."""
    spin = gearbox_loss(p, tab, gear, w_t, 0.0)
    eta = gear_efficiency(p, tab, gear)
    x = t_out / gear_ratio(p, tab, gear) + spin
    if x >= 0.0:
        return x / eta
    return x / (2.0 - eta)


@inline_kernel
def machine_point(p, tab, w, t_m, cand, row):
    """The machine at ``w`` giving ``t_m`` (clipped at its generating envelope: the brakes take
    the rest): writes its torque into ``cand[row]`` and returns its electrical power [W], or NaN
    beyond its motoring envelope."""
    env_mot, env_gen = machine_envelope(p, tab, w)
    if t_m > env_mot:
        return np.nan
    if t_m < -env_gen:
        t_m = -env_gen
    cand[row, D_MACHINE_TORQUE] = t_m
    return t_m * w + machine_loss_power(p, tab, w, t_m)


@kernel
def p2_step_fuel_tables(
    p, tab, v_mean, accel, sin_g, cos_g, w_max_e, w_max_m, n_t, p0, inv_dp, fuel, dec, effort,
    cand, modes,
):  # fmt: skip
    """Least fuel rate [kg/s] at each machine electrical-power node of every step of the P2
    hybrid, and its decisions (``dec[k, i]``: gear, shaft speed, engine torque, machine torque,
    mode); ``w_max_e``, ``w_max_m`` the engine's and the machine's top speeds [rad/s], ``n_t``
    engine torques from zero to full load. ``cand`` is scratch [2, N_DECISIONS]. A step no
    control can drive is driven at the largest fraction of its demand that is feasible
    (``effort[k]``). ``modes``: 1 electric only (K0 open, engine stopped; a step it cannot
    drive stays infeasible), 2 the engine turning only (K0 closed), 3 both."""
    n_steps, n_p = fuel.shape
    k_fd = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    idle = p[L.P_IDLE_SPEED]
    n_gears = int(p[P_N_GEARS])
    for k in range(n_steps):
        w_out = k_fd * v_mean[k]
        t_out_full = wheel_output_torque(p, v_mean[k], accel[k], sin_g[k], cos_g[k])
        scale = 1.0
        for _attempt in range(40):
            t_out = t_out_full * scale if t_out_full > 0.0 else t_out_full
            clear_row(fuel, dec, k, D_MODE)
            p_hi = -INF
            for gear in range(1, n_gears + 1):
                w = gear_ratio(p, tab, gear) * w_out
                if w > w_max_m:
                    continue
                t_shaft = gearbox_input_torque(p, tab, gear, w, t_out)
                cand[0, D_GEAR] = gear
                cand[0, D_SHAFT_SPEED] = w
                # K0 open, engine stopped: electric
                pe = machine_point(p, tab, w, t_shaft, cand, 0) if modes & 1 else np.nan
                if pe == pe:
                    cand[0, D_ENGINE_TORQUE] = 0.0
                    cand[0, D_MODE] = MODE_OFF
                    p_hi = max(p_hi, pe)
                    deposit_segment(fuel, dec, k, p0, inv_dp, pe, pe, 0.0, 0.0, cand)
                if w < idle or w > w_max_e or not modes & 2:
                    continue
                t_acc = accessory_torque(p, w, 1.0)
                # K0 closed, fuel cut: the machine drags the engine
                t_e = motoring_torque(p, tab, w)
                pe = machine_point(p, tab, w, t_shaft - t_e + t_acc, cand, 0)
                if pe == pe:
                    cand[0, D_ENGINE_TORQUE] = t_e
                    cand[0, D_MODE] = MODE_FUEL_CUT
                    p_hi = max(p_hi, pe)
                    deposit_segment(fuel, dec, k, p0, inv_dp, pe, pe, 0.0, 0.0, cand)
                # K0 closed, fuelled: consecutive feasible torques joined
                full = full_load_torque(p, tab, w)
                cand[1, D_GEAR] = gear
                cand[1, D_SHAFT_SPEED] = w
                cand[1, D_MODE] = MODE_FUELLED
                prev_ok = False
                prev_p = prev_f = 0.0
                for it in range(n_t):
                    t_e = full * it / (n_t - 1)
                    pe = machine_point(p, tab, w, t_shaft - t_e + t_acc, cand, 1)
                    if pe != pe:
                        prev_ok = False
                        continue
                    f_e = fuelled_rate(p, tab, w, t_e)
                    cand[1, D_ENGINE_TORQUE] = t_e
                    p_hi = max(p_hi, pe)
                    prev_p, prev_f = chain_point(fuel, dec, k, p0, inv_dp, cand, prev_ok,
                                                 prev_p, prev_f, pe, f_e)  # fmt: skip
                    prev_ok = True
            if (p_hi > -INF and row_any_finite(fuel, k)) or modes == 1:
                break
            scale *= 0.95
        effort[k] = scale
        non_increasing_in_power(fuel, dec, k, p0, inv_dp, p_hi)
