"""Compiled kernels and packing of a generator set: an engine directly coupled to a generator
on one shaft (a series hybrid's range extender).

The shaft (state ``X_INPUT_SPEED``, the genset speed) carries the engine's brake torque, the
generator's torque (its own first-order lag, state ``X_GEN_TORQUE``) and their inertias:
``J dw/dt = T_e + T_g``. The generator's electrical power is ``T_g w + P_loss(w, T_g)`` from
its loss map (negative when it delivers to the DC bus). Its MCU (1 kHz) holds the genset speed
at the supervisor's target with a PI loop on top of the engine-torque estimate the ECU shares,
cranks the engine (motoring) to its start speed, and is idle when the genset is off; the ECU
turns the torque request into throttle as for any engine.
"""

from __future__ import annotations

import numpy as np

from ..core import layout as L
from ..core.interp import clip, lookup1, lookup2
from ..core.jit import inline_kernel, kernel
from .engine_kernels import engine_on_shaft, engine_torque_and_fuel, shaft_fade
from .grids import grid_descriptor
from .isa import IsaMap, IsaParams

#: parameter slots of the generator (the first of the series architecture's P_ARCH slots)
P_GEN_W0 = L.P_ARCH + 0  # loss-map speed grid: first point [rad/s]
P_GEN_INV_DW = L.P_ARCH + 1
P_GEN_T0 = L.P_ARCH + 2  # loss-map torque grid: first point [N m]
P_GEN_INV_DT = L.P_ARCH + 3
P_GEN_INV_TAU = L.P_ARCH + 4  # inverse torque time constant [1/s]
P_GEN_SPEED_KP = L.P_ARCH + 5  # genset speed control [N m per rad/s]
P_GEN_SPEED_KI = L.P_ARCH + 6  # [N m per rad]
P_GEN_MAX_TORQUE = L.P_ARCH + 7  # [N m]
#: the slots the architecture may use after these
N_GEN_PARAMS = 8
#: controller memory: the speed loop's integral [N m]
C_GEN_SPEED_I = L.C_ARCH + 0
N_GEN_CONTROLLER_STATES = 1

AUDIT_TERMS = (("generator_loss_j", L.X_E_GEN_LOSS, "generator and inverter losses"),)
#: states it owns: (index, absolute tolerance)
STATES = ((L.X_GEN_TORQUE, 0.02), (L.X_INPUT_SPEED, 0.01))
#: log channels it fills
LOG_CHANNELS = ("generator_torque_n_m", "generator_electrical_power_w")


@inline_kernel
def generator_loss_power(p, tab, w_pos, torque):
    """Loss power [W] of generator and inverter at ``w_pos`` >= 0 and shaft ``torque``; the
    inverter is off (no loss) with the shaft stopped and no torque asked."""
    if abs(torque) < 0.05 and w_pos < 1.0:
        return 0.0
    return lookup2(
        tab, p, L.T_GEN_LOSS,
        p[P_GEN_W0], p[P_GEN_INV_DW], p[P_GEN_T0], p[P_GEN_INV_DT], w_pos, torque,
    )  # fmt: skip


@inline_kernel
def generator_envelope(p, tab, w_pos):
    """(motoring, generating) torque magnitudes [N m] of the generator at ``w_pos``."""
    t_mot = lookup1(tab, p, L.T_GEN_MAX_MOTOR, p[P_GEN_W0], p[P_GEN_INV_DW], w_pos)
    t_gen = lookup1(tab, p, L.T_GEN_MAX_GEN, p[P_GEN_W0], p[P_GEN_INV_DW], w_pos)
    return t_mot, t_gen


@inline_kernel
def genset_shaft(x, u, p, tab, dx, aux):
    """The genset shaft: engine and generator torques on their joint inertia, the generator's
    lag, losses and electrical power; writes the engine's terms too. Returns the generator's
    electrical power [W] (negative delivering) and the mechanical accessory's power [W]."""
    w, fade_w, t_engine, t_accessory = engine_on_shaft(x, u, p, tab, dx, aux)
    w_pos = w if w > 0.0 else 0.0
    t_gen = x[L.X_GEN_TORQUE]
    p_loss_w = generator_loss_power(p, tab, w_pos, t_gen)
    p_elec_w = t_gen * w + p_loss_w
    dx[L.X_INPUT_SPEED] = (t_engine + t_gen - t_accessory) * p[L.P_INV_INPUT_INERTIA]
    dx[L.X_GEN_TORQUE] = (u[L.U_GEN_TORQUE] - t_gen) * p[P_GEN_INV_TAU]
    dx[L.X_E_GEN_LOSS] = p_loss_w
    dx[L.X_E_GEN_ELECTRICAL] = -p_elec_w
    aux[L.A_GEN_ELEC_POWER] = p_elec_w
    return p_elec_w, t_accessory * w


@kernel
def generator_mcu_step(u, r, cs, x, p, tab, dt):
    """Generator control (1 kHz): with the genset wanted on (``R_ENGINE_ON``), hold its speed
    at ``R_TARGET_SPEED`` — torque = -(engine torque estimate) + PI on the speed error, within
    the envelope, the integral frozen while saturated; off, no torque (the engine's friction
    stops the shaft)."""
    if r[L.R_ENGINE_ON] < 0.5:
        cs[C_GEN_SPEED_I] = 0.0
        u[L.U_GEN_TORQUE] = 0.0
        return
    w = x[L.X_INPUT_SPEED]
    w_pos = w if w > 0.0 else 0.0
    t_engine, _ = engine_torque_and_fuel(x, u, p, tab, w_pos, shaft_fade(p, w))
    t_mot, t_gen = generator_envelope(p, tab, w_pos)
    err = r[L.R_TARGET_SPEED] - w
    t_cmd = -t_engine + p[P_GEN_SPEED_KP] * err + cs[C_GEN_SPEED_I]
    t_out = clip(t_cmd, -t_gen, t_mot)
    if t_out == t_cmd or (t_cmd > t_mot and err < 0.0) or (t_cmd < -t_gen and err > 0.0):
        t_full = p[P_GEN_MAX_TORQUE]
        cs[C_GEN_SPEED_I] = clip(cs[C_GEN_SPEED_I] + p[P_GEN_SPEED_KI] * err * dt, -t_full, t_full)
    u[L.U_GEN_TORQUE] = t_out


def pack_generator(
    params: IsaParams,
    gen_map: IsaMap,
    speed_kp: float,
    speed_ki: float,
    p: np.ndarray,
    tables: dict,
) -> None:
    """The generator's slots of ``p`` and its tables; its rotor adds to the genset shaft."""
    p[L.P_INPUT_INERTIA] += params.inertia_kg_m2
    p[P_GEN_INV_TAU] = 1.0 / params.torque_time_constant_s
    p[P_GEN_W0], p[P_GEN_INV_DW] = grid_descriptor(gen_map.speed_grid_rad_s, "generator speed")
    p[P_GEN_T0], p[P_GEN_INV_DT] = grid_descriptor(gen_map.torque_grid_n_m, "generator torque")
    p[P_GEN_MAX_TORQUE] = params.max_torque_n_m
    p[P_GEN_SPEED_KP] = speed_kp
    p[P_GEN_SPEED_KI] = speed_ki
    tables[L.T_GEN_LOSS] = gen_map.loss_power_w
    tables[L.T_GEN_MAX_MOTOR] = gen_map.max_torque_motoring_n_m
    tables[L.T_GEN_MAX_GEN] = gen_map.max_torque_generating_n_m
