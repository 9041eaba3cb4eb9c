"""Compiled building blocks the supervisory strategies share: what the pedals ask for, the
filtered demand, the engine-speed target's rate limit, the ratio that leads its lag, the fuel
cut's hysteresis, and the requests held for the local controllers.
"""

from __future__ import annotations

import math

from ..components.body_kernels import road_load_force
from ..core import layout as L
from ..core.interp import clip, lookup1, lookup_sliced
from ..core.jit import inline_kernel, kernel

#: an accelerator below this counts as released for the fuel-cut delay [-]
OVERRUN_PEDAL = 0.01


@kernel
def leading_ratio(p, w_out, k, a_dem, w_engine):
    """The ratio that puts the engine at ``w_engine`` [rad/s] at IVT output speed ``w_out``,
    leading the 0.1 s ratio lag by the demanded acceleration ``a_dem`` [m/s2] (this is also
    what launches the car out of geared neutral), within the forward ratio range."""
    return clip((w_out + p[L.P_TAU_RATIO] * k * a_dem) / w_engine, 0.0, p[L.P_RATIO_MAX])


@kernel
def driver_demand(p, tab, acc, brk, v, grade):
    """What the pedals ask for: wheel torque [N m] and power [W], brake torque at the wheels
    [N m], the vehicle acceleration that implies against the road load [m/s2], and the IVT
    output torque [N m] that gives the wheel torque through the final drive."""
    r_wheel = p[L.P_WHEEL_RADIUS]
    t_wheel_max = lookup1(tab, p, L.T_MAX_WHEEL_TORQUE, p[L.P_V_GRID0], p[L.P_V_INV_DV], v)
    t_wheel_dem = acc * t_wheel_max
    p_wheel_dem = t_wheel_dem * v / r_wheel
    t_brake_dem = brk * p[L.P_BRAKE_MAX_TORQUE]
    f_road = road_load_force(p, v, math.sin(grade), math.cos(grade))
    a_dem = ((t_wheel_dem - t_brake_dem) / r_wheel - f_road) / p[L.P_EQUIVALENT_MASS]
    t_out_dem = t_wheel_dem / (p[L.P_FINAL_DRIVE_RATIO] * p[L.P_FINAL_DRIVE_EFFICIENCY])
    return t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_out_dem


@kernel
def filter_demand(cs, p, p_wheel_dem, acc, dt):
    """The supervisor's memory of the demand: the wheel power filtered for the engine-speed
    choice (so pedal ripple does not swing the ratio), and how long the accelerator has been
    released (for the fuel-cut delay)."""
    cs[L.C_POWER_FILT] += (p_wheel_dem - cs[L.C_POWER_FILT]) * dt / (p[L.P_POWER_FILTER_TAU] + dt)
    cs[L.C_OVERRUN_TIMER] = cs[L.C_OVERRUN_TIMER] + dt if acc <= OVERRUN_PEDAL else 0.0


@kernel
def write_requests(r, t_engine, ratio, t_brake, t_isa, fuel_on, engine_on, w_target, p_wheel, mode):
    """The supervisory requests held for the local controllers until the next SCU tick."""
    r[L.R_ENGINE_TORQUE] = t_engine
    r[L.R_RATIO] = ratio
    r[L.R_CLUTCH] = 1.0
    r[L.R_BRAKE_TORQUE] = t_brake
    r[L.R_ISA_TORQUE] = t_isa
    r[L.R_FUEL_ON] = fuel_on
    r[L.R_ENGINE_ON] = engine_on
    r[L.R_TARGET_SPEED] = w_target
    r[L.R_WHEEL_POWER] = p_wheel
    r[L.R_MODE] = mode


@kernel
def fuel_cut_allowed(cs, p, w):
    """Overrun fuel cut with hysteresis, so the fuel does not chatter: it starts once the
    accelerator has been released for the vehicle's fuel-cut delay (``p[P_FUEL_CUT_DELAY]``;
    the brake plays no part) and the engine, at ``w`` [rad/s], is above the fuel-cut speed
    (less 2 %); once on, it holds down to the resume speed, where the ECU brings the fuel
    back."""
    if cs[L.C_FUEL_ON] < 0.5:
        return w > p[L.P_FUEL_RESUME_SPEED]
    if cs[L.C_OVERRUN_TIMER] < p[L.P_FUEL_CUT_DELAY]:
        return False
    return w > 0.98 * p[L.P_FUEL_CUT_SPEED]


@kernel
def rate_limited_target(cs, p, w_target, dt):
    """The engine speed target moved toward ``w_target`` at a limited rate; returns the new
    target and its rate of change (the CVT "rubber band": the ratio never asks the engine to
    speed up faster than its spare torque allows)."""
    w_prev = cs[L.C_TARGET_SPEED]
    w_new = clip(
        w_target, w_prev - p[L.P_TARGET_RATE_DOWN] * dt, w_prev + p[L.P_TARGET_RATE_UP] * dt
    )
    cs[L.C_TARGET_SPEED] = w_new
    return w_new, (w_new - w_prev) / dt


@inline_kernel
def equivalence_factor(p, soc):
    """The ECMS's equivalence factor ``s = s0 + K (SOC_target - SOC)`` within its range."""
    return clip(
        p[L.P_ECMS_S0] + p[L.P_ECMS_KP] * (p[L.P_SOC_TARGET] - soc),
        p[L.P_ECMS_S_MIN],
        p[L.P_ECMS_S_MAX],
    )


@inline_kernel
def ecms_factor_index(cs, p, soc):
    """The equivalence factor (:func:`equivalence_factor`, kept in ``cs`` for the log) as a
    fractional index into the ECMS tables' ``s`` slices."""
    s_factor = equivalence_factor(p, soc)
    cs[L.C_ECMS_S] = s_factor
    return (s_factor - p[L.P_ECMS_SG0]) * p[L.P_ECMS_INV_DS]


@inline_kernel
def ecms_lookup(tab, p, table, s_index, p_wheel, v):
    """An ECMS table ``[s x wheel power, vehicle speed]`` at (s, wheel power, speed)."""
    return lookup_sliced(
        tab, p, table, int(p[L.P_ECMS_NP]), s_index,
        p[L.P_ECMS_P0], p[L.P_ECMS_INV_DP], p[L.P_ECMS_V0], p[L.P_ECMS_INV_DV], p_wheel, v,
    )  # fmt: skip
