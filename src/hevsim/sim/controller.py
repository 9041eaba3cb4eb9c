"""The step interface of a supervisory controller (SCU), run against the compiled plant.

A supervisory controller is any object with

* ``name`` (str) and ``period_s`` (float, a whole multiple of the communication interval;
  the paper's SCU runs at 8 ms);
* ``reset(vehicle, cycle)`` — called once before the run;
* ``step(sensors: Sensors) -> Commands`` — called at every tick of its period.

Which commands it gives and which sensors it reads depend on the vehicle's architecture
(:class:`hevsim.architectures.base.ControlInterface`, ``Architecture.control``): the IVT
vehicles take an engine torque, an IVT ratio, a brake torque and the ISA's; ``conventional_at``
an engine torque, a gear, the converter lock-up and a brake torque; ``bev`` a motor torque and
a brake torque; ``p2_at`` an engine and a machine torque, K0, a gear, the lock-up and a brake
torque; ``power_split`` an engine torque and speed target (MG1 holds it), a ring torque (MG2
gives it) and a brake torque; ``series`` the genset's engine torque and speed target (the
generator holds it), the traction motor's torque and a brake torque, and the genset's on/off.
A sensor the architecture does not offer reads NaN; a command it does not take is refused.

It keeps its own state. A controller that also defines ``bind(run)`` is given the
:class:`~hevsim.sim.stepping.SteppedRun` before ``reset`` (to read the plant's arrays, e.g.
to mirror the built-in strategy in a test). ``hevsim.simulate(vehicle, cycle,
controller=...)`` advances the compiled plant and the compiled local controllers (driver,
ECU, MCU, BCU at 1 kHz, TCU at 8 ms) one controller period at a time and calls Python only at
the ticks; the commands are held (zero-order hold) until the next tick, exactly as the
built-in SCU's are. The local
controllers still translate and saturate the commands (ECU: torque to throttle and idle
control; TCU: ratio range; BCU: brake range; MCU: ISA envelope and battery limits).

Signals (SI units, in the names):

==========================  ========  ===========================================================
sensor                      unit      meaning
==========================  ========  ===========================================================
time_s                      s         simulation time of the tick
accelerator_pedal           -         driver's accelerator 0..1 (Table 6 PID)
brake_pedal                 -         driver's brake 0..1
vehicle_speed_m_s           m/s       vehicle speed
engine_speed_rad_s          rad/s     engine (crankshaft) speed: the input shaft (IVT, automatic),
                                      the engine shaft (P2), the carrier (power-split), the genset
ratio                       -         IVT ratio R = w_out / w_in (0 geared neutral)
clutch_engagement           -         clutch engagement 0..1
grade_rad                   rad       road grade
max_wheel_torque_n_m        N m       the wheel torque the full accelerator asks for at this speed
wheel_torque_demand_n_m     N m       accelerator x max_wheel_torque_n_m
brake_torque_demand_n_m     N m       brake pedal x the maximum brake torque
engine_full_load_n_m        N m       the engine's full-load torque at this speed
soc                         -         battery state of charge (NaN without a battery)
battery_voltage_v           V         terminal voltage (NaN without a battery)
isa_torque_n_m              N m       ISA torque now (0 without an ISA)
isa_torque_min_n_m          N m       most generating torque the ISA and battery allow now
isa_torque_max_n_m          N m       most motoring torque the ISA and battery allow now
gear                        -         engaged gear of a stepped gearbox (the old one while shifting)
shifting                    -         1 while the gearbox runs a shift, 0 in gear
turbine_speed_rad_s         rad/s     gearbox input speed (converter turbine, or the clutch's)
lockup_engagement           -         lock-up clutch engagement 0..1 (DCT, AMT: launch clutch)
motor_speed_rad_s           rad/s     traction machine speed (bev, series; P2 machine; MG2)
motor_torque_n_m            N m       traction machine torque now (bev, series; P2 machine; MG2)
motor_torque_min_n_m        N m       most generating torque the machine and battery allow now
motor_torque_max_n_m        N m       most motoring torque the machine and battery allow now
mg1_speed_rad_s             rad/s     MG1 (sun) speed of the power-split
mg1_torque_n_m              N m       MG1 torque now (power-split)
k0_engagement               -         K0 disconnect clutch engagement 0..1 (P2)
k0_locked                   -         1 while K0 is locked (engine and machine shafts as one)
battery_discharge_limit_w   W         most power the battery gives now (terminal)
battery_charge_limit_w      W         most power the battery takes now (terminal)
==========================  ========  ===========================================================

==========================  ========  ===========================================================
command                     unit      meaning (range checked at every tick)
==========================  ========  ===========================================================
engine_torque_n_m           N m       engine brake-torque request (ECU: to throttle, idle floor)
ratio                       -         IVT ratio request, within the IVT's ratio range
brake_torque_n_m            N m       friction brake torque at the wheels, 0..max
isa_torque_n_m              N m       ISA torque request, within +-its maximum torque (0 default)
clutch                      -         clutch engagement request 0..1 (1 default)
fuel_on                     bool      False cuts fuel (True default)
engine_on                   bool      False lets the engine stop (True default)
gear                        -         gear wanted, a whole number 1..n (TCU: one shift at a time)
lockup                      -         converter lock-up wanted 0..1 (0 default; a DCT's or AMT's
                                      launch clutch is the TCU's own)
motor_torque_n_m            N m       traction machine torque request, within +-its maximum torque
engine_speed_target_rad_s   rad/s     engine speed held by MG1 (power-split) or the generator
                                      (series), 0..the engine's (genset's) maximum speed
ring_torque_n_m             N m       torque at the power-split's ring: MG2 gives it less MG1's
                                      reaction, within its envelope and the battery
k0                          -         K0 engagement request 0..1 (P2; 1 default)
==========================  ========  ===========================================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Protocol, runtime_checkable

from ..errors import SimulationError
from .stepping import SteppedRun, check_steppable


class ControllerError(SimulationError):
    """A user's controller raised, or returned a missing, non-finite or out-of-range command."""


_NAN = math.nan


@dataclass(frozen=True)
class Sensors:
    """What a supervisory controller reads at a tick (see the module docstring for units);
    a sensor the vehicle's architecture does not offer is NaN."""

    time_s: float
    accelerator_pedal: float
    brake_pedal: float
    vehicle_speed_m_s: float
    engine_speed_rad_s: float = _NAN
    ratio: float = _NAN
    clutch_engagement: float = _NAN
    grade_rad: float = 0.0
    max_wheel_torque_n_m: float = _NAN
    wheel_torque_demand_n_m: float = _NAN
    brake_torque_demand_n_m: float = _NAN
    engine_full_load_n_m: float = _NAN
    soc: float = _NAN
    battery_voltage_v: float = _NAN
    isa_torque_n_m: float = _NAN
    isa_torque_min_n_m: float = _NAN
    isa_torque_max_n_m: float = _NAN
    gear: float = _NAN
    shifting: float = _NAN
    turbine_speed_rad_s: float = _NAN
    lockup_engagement: float = _NAN
    motor_speed_rad_s: float = _NAN
    motor_torque_n_m: float = _NAN
    motor_torque_min_n_m: float = _NAN
    motor_torque_max_n_m: float = _NAN
    mg1_speed_rad_s: float = _NAN
    mg1_torque_n_m: float = _NAN
    k0_engagement: float = _NAN
    k0_locked: float = _NAN
    battery_discharge_limit_w: float = _NAN
    battery_charge_limit_w: float = _NAN


@dataclass(frozen=True)
class Commands:
    """What a supervisory controller asks for until its next tick. Give the commands of the
    vehicle's architecture (a field left at None is not given: a required one is refused, an
    optional one takes its default)."""

    engine_torque_n_m: float | None = None
    ratio: float | None = None
    brake_torque_n_m: float | None = None
    isa_torque_n_m: float | None = None
    clutch: float | None = None
    fuel_on: bool | None = None
    engine_on: bool | None = None
    gear: float | None = None
    lockup: float | None = None
    motor_torque_n_m: float | None = None
    engine_speed_target_rad_s: float | None = None
    ring_torque_n_m: float | None = None
    k0: float | None = None


COMMAND_NAMES = tuple(f.name for f in fields(Commands))
#: the commands the paper's IVT vehicles require (each architecture names its own:
#: ``Architecture.control.required``)
REQUIRED_COMMANDS = ("engine_torque_n_m", "ratio", "brake_torque_n_m")
#: commands that are switches (True/False)
BOOL_COMMANDS = ("fuel_on", "engine_on")


@runtime_checkable
class SupervisoryController(Protocol):
    """The protocol a user's supervisory controller follows."""

    name: str
    period_s: float

    def reset(self, vehicle: Any, cycle: Any) -> None:
        """Prepare for a run of ``vehicle`` on ``cycle``."""

    def step(self, sensors: Sensors) -> Commands | Mapping[str, float]:
        """Commands until the next tick."""


class BuiltinSupervisor:
    """hevsim's own compiled supervisory strategy behind the step interface.

    It calls the same compiled SCU step on the run's own state, so a run through the step
    interface reproduces the compiled path to the last digit (a test holds them equal).
    """

    name = "hevsim built-in SCU"

    def __init__(self, period_s: float = 0.008) -> None:
        self.period_s = period_s
        self._run: SteppedRun | None = None

    def reset(self, vehicle: Any, cycle: Any) -> None:
        """Nothing to prepare: the built-in strategy's memory lives in the run's arrays."""

    def bind(self, run: SteppedRun) -> None:
        """Give the controller the run's arrays (called by the runner)."""
        self._run = run

    def step(self, sensors: Sensors) -> Commands:
        run = self._run
        if run is None:
            raise RuntimeError("BuiltinSupervisor.step called outside a run")
        out: dict[str, Any] = run.builtin_requests(self.period_s)
        for key in BOOL_COMMANDS:
            if key in out:
                out[key] = out[key] > 0.5
        return Commands(**out)  # the architecture's commands; the others stay None


def read_sensors(run: SteppedRun) -> Sensors:
    """The sensor values of the run at a tick."""
    return Sensors(**run.sensor_values())


def write_commands(
    run: SteppedRun, name: str, t_s: float, out: Any, sensors: Sensors, external: bool = True
) -> None:
    """Check a controller's output and hold it as the run's requests, or raise naming the
    controller, the signal and the time."""
    control = run.control
    accepted = control.command_names
    if isinstance(out, Commands):
        given = {n: getattr(out, n) for n in COMMAND_NAMES if getattr(out, n) is not None}
    elif isinstance(out, Mapping):
        unknown = sorted(set(out) - set(COMMAND_NAMES))
        if unknown:
            raise ControllerError(
                f"controller {name!r} at t = {t_s:.3f} s: unknown command(s) {unknown}; "
                f"known: {', '.join(COMMAND_NAMES)}"
            )
        given = dict(out)
    else:
        raise ControllerError(
            f"controller {name!r} at t = {t_s:.3f} s: step() returned {type(out).__name__}, "
            "expected hevsim.cosim.Commands or a mapping of command names"
        )
    arch = run.run.architecture.name
    foreign = [n for n in given if n not in accepted]
    if foreign:
        raise ControllerError(
            f"controller {name!r} at t = {t_s:.3f} s: architecture {arch!r} takes no "
            f"command {foreign[0]!r}; its commands: {', '.join(accepted)}"
        )
    missing = [n for n in control.required if n not in given]
    if missing:
        raise ControllerError(
            f"controller {name!r} at t = {t_s:.3f} s: missing command {missing[0]!r} "
            f"(architecture {arch!r} requires {', '.join(control.required)})"
        )
    values = dict(control.defaults) | given
    numeric: dict[str, float] = {}
    for key, (lo, hi) in run.request_limits().items():
        value = values[key]
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ControllerError(
                f"controller {name!r} at t = {t_s:.3f} s: {key} = {values[key]!r} is not a number"
            ) from None
        if not math.isfinite(value):
            raise ControllerError(f"controller {name!r} at t = {t_s:.3f} s: {key} = {value}")
        tol = 1e-9 * max(1.0, abs(hi))
        if value < lo - tol or value > hi + tol:
            raise ControllerError(
                f"controller {name!r} at t = {t_s:.3f} s: {key} = {value:g} is outside its "
                f"range [{lo:g}, {hi:g}]"
            )
        numeric[key] = value
    for key in BOOL_COMMANDS:
        if key in values:
            numeric[key] = 1.0 if bool(values[key]) else 0.0
    for key in control.integers:
        if numeric[key] != round(numeric[key]):
            raise ControllerError(
                f"controller {name!r} at t = {t_s:.3f} s: {key} = {numeric[key]:g} is not a "
                "whole number"
            )
    wheel_power_w = None
    if external:
        wheel_power_w = (
            sensors.wheel_torque_demand_n_m * sensors.vehicle_speed_m_s / run.run.wheel_radius_m
        )
    run.hold_requests(numeric, wheel_power_w)


def run_with_controller(run, controller, vehicle, cycle, arrays):
    """Advance the packed ``run`` one controller period at a time, calling ``controller`` at
    its ticks; returns (final state, log rows written), filling ``arrays`` as the compiled
    loop does."""
    name = str(getattr(controller, "name", type(controller).__name__))
    check_steppable(run, f"controller {name!r}")
    dt = run.dt_s
    period = getattr(controller, "period_s", None)
    if not isinstance(period, (int, float)) or not period > 0:
        raise ControllerError(f"controller {name!r}: period_s must be a positive number of seconds")
    n_scu = round(period / dt)
    if n_scu < 1 or abs(n_scu * dt - period) > 1e-9 * max(1.0, period):
        raise ControllerError(
            f"controller {name!r}: period_s = {period:g} s is not a whole multiple of the "
            f"communication interval {dt:g} s"
        )
    stepped = SteppedRun(run, arrays, scu_period_steps=n_scu)
    builtin = isinstance(controller, BuiltinSupervisor)
    if builtin:
        controller.period_s = n_scu * dt
    if callable(getattr(controller, "bind", None)):
        controller.bind(stepped)
    try:
        controller.reset(vehicle, cycle)
    except Exception as exc:
        raise ControllerError(f"controller {name!r} raised in reset(): {exc!r}") from exc
    while True:
        stepped.advance()
        if stepped.done:
            break
        t_s = stepped.time_s
        sensors = read_sensors(stepped)
        try:
            out = controller.step(sensors)
        except ControllerError:
            raise
        except Exception as exc:
            raise ControllerError(
                f"controller {name!r} raised at t = {t_s:.3f} s: {exc!r}"
            ) from exc
        write_commands(stepped, name, t_s, out, sensors, external=not builtin)
    return stepped.x, stepped.n_logged
