"""The paper's baseline: a conventional car with the 3.3 L SIDI engine and the IVT (paper
Table 3). One input shaft (engine, flywheel, IVT input) joined to the vehicle by the IVT,
its clutch and the final drive; the engine runs on the tank-to-wheel optimal operating line.
"""

from __future__ import annotations

from ..components.body_kernels import AUDIT_TERMS as BODY_AUDIT
from ..components.body_kernels import bcu_step
from ..components.engine_kernels import (
    AUDIT_TERMS as ENGINE_AUDIT,
)
from ..components.engine_kernels import (
    ecu_step_at,
)
from ..components.ivt_kernels import AUDIT_TERMS as IVT_AUDIT
from ..components.ivt_kernels import ivt_loss_at, tcu_step
from ..controllers.driver_kernels import driver_step
from ..controllers.supervisor_kernels import (
    driver_demand,
    filter_demand,
    fuel_cut_allowed,
    leading_ratio,
    rate_limited_target,
    write_requests,
)
from ..core import layout as L
from ..core.interp import lookup2
from ..core.jit import inline_kernel, kernel
from .base import Architecture
from .fuel import fuel_summary
from .ivt_driveline import (
    IVT_CHANNELS,
    IVT_COMPONENTS,
    IVT_CONTROL,
    engine_on_shaft,
    ivt_initial_state,
    ivt_interval_events,
    shaft_to_vehicle,
)


@kernel
def derivatives(x, u, p, tab, dx, aux):
    """Time derivatives ``dx`` of the states ``x`` under held inputs ``u``; fills ``aux``.

    The input shaft carries the engine's torque less the mechanical accessory's; the IVT and
    clutch join it to the vehicle, which the road load and the brakes resist.
    """
    w, fade_w, t_engine, t_accessory = engine_on_shaft(x, u, p, tab, dx, aux)
    shaft_to_vehicle(x, u, p, tab, dx, aux, t_engine - t_accessory, fade_w)
    dx[L.X_E_ACCESSORY] = t_accessory * w


@kernel
def scu_step(r, cs, x, acc, brk, p, tab, grade, dt, status):
    """Supervisory controller (8 ms): engine torque, ratio, clutch, brake and ISA requests.

    The engine runs on the tank-to-wheel optimal operating line: for the demanded wheel power
    at this vehicle speed, the engine speed with least fuel (IVT and final-drive losses
    included) comes from a table built before the run; the ratio puts the engine there, the
    engine torque delivers the demanded output torque at the actual ratio.
    """
    v = x[L.X_VEHICLE_SPEED]
    w = x[L.X_INPUT_SPEED]
    ratio = x[L.X_RATIO]
    k = p[L.P_FINAL_DRIVE_RATIO] / p[L.P_WHEEL_RADIUS]
    w_out = k * v
    idle = p[L.P_IDLE_SPEED]

    t_wheel_dem, p_wheel_dem, t_brake_dem, a_dem, t_out_dem = driver_demand(
        p, tab, acc, brk, v, grade
    )

    mode = L.MODE_TRACTION
    fuel_on = 1.0
    engine_on = 1.0
    t_isa_req = 0.0
    t_brake_req = t_brake_dem
    standstill = v < 0.1 and acc <= 0.0

    # the engine speed follows a filtered power demand, so pedal ripple does not swing the
    # ratio (a CVT controller's usual guard against "rubber band" oscillation)
    filter_demand(cs, p, p_wheel_dem, acc, dt)
    if standstill:
        mode = L.MODE_STANDSTILL
        w_target = idle
    elif acc > 0.0:
        w_target = lookup2(
            tab,
            p,
            L.T_OPTIMAL_SPEED,
            p[L.P_PW_GRID0],
            p[L.P_PW_INV_DPW],
            p[L.P_V_GRID0],
            p[L.P_V_INV_DV],
            cs[L.C_POWER_FILT],
            v,
        )
    else:
        # overrun: hold the engine just above the fuel-resume speed, fuel cut
        w_target = p[L.P_FUEL_CUT_SPEED]
        mode = L.MODE_OVERRUN

    # the engine speed target moves at a limited rate, so the ratio never asks the engine to
    # speed up faster than its spare torque allows (the CVT "rubber band")
    w_target, target_accel = rate_limited_target(cs, p, w_target, dt)

    # ratio: put the engine at its target speed, leading the ratio lag by the demanded
    # acceleration (this also launches the car from geared neutral)
    ratio_req = leading_ratio(p, w_out, k, a_dem, w_target)
    if standstill:
        ratio_req = 0.0

    # engine torque: output torque through the actual ratio plus what the IVT and the
    # accessories take, plus a governor that brings the engine to its target speed
    w_acc = w if w > p[L.P_SPEED_REG_ENGINE] else p[L.P_SPEED_REG_ENGINE]
    t_acc = p[L.P_ACCESSORY_MECH_POWER] / w_acc
    t_engine_req = (
        ratio * t_out_dem
        + ivt_loss_at(p, tab, ratio, t_out_dem, w)
        + t_acc
        + p[L.P_GOVERNOR_GAIN] * (w_target - w)
        + p[L.P_INPUT_INERTIA] * target_accel
    )

    if mode == L.MODE_OVERRUN:
        if v > p[L.P_FUEL_CUT_VEHICLE_SPEED]:
            # fuel cut once the ratio has brought the engine up to the fuel-cut speed; until
            # then it runs fuelled at no load while the vehicle pulls it up
            t_engine_req = 0.0
            if fuel_cut_allowed(cs, p, w):
                fuel_on = 0.0
        else:
            mode = L.MODE_IDLE
            w_target = idle
            cs[L.C_TARGET_SPEED] = idle
            # the engine idles through the ratio, which leads the demanded deceleration, so a
            # braked car reaches geared neutral instead of creeping against its brakes
            ratio_req = leading_ratio(p, w_out, k, a_dem, idle)
            t_engine_req = t_acc + ivt_loss_at(p, tab, ratio, 0.0, w)

    write_requests(
        r,
        t_engine_req,
        ratio_req,
        t_brake_req,
        t_isa_req,
        fuel_on,
        engine_on,
        w_target,
        p_wheel_dem,
        mode,
    )


@inline_kernel
def local_step(u, r, cs, x, p, tab, dt, status):
    """The 1 kHz units: ECU and BCU (inlined: no call)."""
    ecu_step_at(u, r, cs, p, tab, dt, x[L.X_INPUT_SPEED])
    bcu_step(u, r, p)


def _bindings(vehicle):
    return "conventional_ivt", {
        "driver_step": driver_step,
        "plant_derivatives": derivatives,
        "supervisor_step": scu_step,
        "transmission_step": tcu_step,
        "local_step": local_step,
        "interval_events": ivt_interval_events,
    }


def _initial_state(vehicle, v0_m_s, initial_soc, packing):
    ivt_initial_state(vehicle, v0_m_s, packing)


ARCHITECTURE = Architecture(
    name="conventional_ivt",
    description="engine and IVT (the paper's baseline)",
    required_tables=("engine", "ivt", "body", "accessory", "supervisor"),
    components=IVT_COMPONENTS,
    bindings=_bindings,
    initial_state=_initial_state,
    summary=lambda vehicle, packing, x0, x1, status, audit, duration_s: fuel_summary(
        packing, x0, x1, status, audit, duration_s
    ),
    audit_terms=ENGINE_AUDIT + IVT_AUDIT + BODY_AUDIT,
    channels=IVT_CHANNELS,
    has_engine=True,
    has_battery=False,
    optional_tables=("engine_thermal",),
    n_states=L.N_STATES,  # the engine's thermal node is appended last
    control=IVT_CONTROL,
)
