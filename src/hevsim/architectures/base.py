"""What an architecture is: a named powertrain assembled from components.

An :class:`Architecture` says which vehicle-file tables it needs, how a vehicle becomes the
kernel's parameter array and tables (a loop over its components' packers), which compiled loop
runs it (the generic loop of :mod:`hevsim.core.loop` specialised with its topology and
controllers), its initial state, its summary figures and its energy-audit terms. Each
architecture module defines one ``ARCHITECTURE``; :mod:`hevsim.architectures` finds them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..core import layout as L
from ..core.assemble import specialise
from ..core.loop import TEMPLATES


@dataclass
class Packing:
    """What the components' packers fill: the parameter array, the tables by slot, the
    initial state, the solver's absolute tolerances, and the maps kept for the result."""

    p: np.ndarray = field(default_factory=lambda: np.zeros(L.N_PARAMS))
    tables: dict[int, np.ndarray] = field(default_factory=dict)
    x0: np.ndarray = field(default_factory=lambda: np.zeros(L.N_STATES))
    atol: np.ndarray = field(default_factory=lambda: np.full(L.N_STATES, 1.0))
    maps: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ControlInterface:
    """What a user's supervisory controller commands and reads on an architecture (the step
    interface of :mod:`hevsim.sim.controller` and the plant FMU; ``docs/cosim.md``).

    Attributes
    ----------
    commands : tuple of (str, int)
        each command it accepts (a field of :class:`hevsim.cosim.Commands`) and the request
        slot (``layout.R_*``) it is held in, in order
    required : tuple of str
        commands a controller must give at every tick
    sensors : tuple of str
        sensors (fields of :class:`hevsim.cosim.Sensors`) it offers beside the common ones of
        :data:`COMMON_SENSORS`; every other sensor reads NaN
    defaults : tuple of (str, float)
        the value of each optional command a controller leaves out
    limits : callable
        ``(p) -> {command: (lo, hi)}``: the range of each numeric command (from the packed
        parameters)
    read : callable
        ``(stepped run) -> {sensor: value}``: its own sensors' values at a tick
    bus : callable, optional
        ``(r, x, p, tab) -> None``: fills what its local controllers read beside the commands
        (a TCU's speeds and torque estimate), after a controller from outside has spoken
    integers : tuple of str
        numeric commands that must be whole numbers (a gear)
    """

    commands: tuple[tuple[str, int], ...]
    required: tuple[str, ...]
    sensors: tuple[str, ...]
    defaults: tuple[tuple[str, float], ...]
    limits: Callable[[np.ndarray], dict[str, tuple[float, float]]]
    read: Callable[[Any], dict[str, float]]
    bus: Callable | None = None
    integers: tuple[str, ...] = ()

    @property
    def command_names(self) -> tuple[str, ...]:
        """The commands it accepts, in order."""
        return tuple(name for name, _ in self.commands)


#: sensors every architecture offers (the driver's pedals, the road, the demand)
COMMON_SENSORS = (
    "time_s",
    "accelerator_pedal",
    "brake_pedal",
    "vehicle_speed_m_s",
    "grade_rad",
    "max_wheel_torque_n_m",
    "wheel_torque_demand_n_m",
    "brake_torque_demand_n_m",
)


@dataclass(frozen=True)
class Architecture:
    """A powertrain architecture.

    Attributes
    ----------
    name : str
        the value of ``[powertrain] architecture`` in a vehicle file
    description : str
        one line for ``hevsim vehicles``
    required_tables : tuple of str
        vehicle-file tables this architecture needs (beside ``name`` and ``powertrain``)
    components : tuple of callables
        packers ``(vehicle, packing) -> None``, run in order
    bindings : callable
        ``vehicle -> (variant name, hook bindings)`` for :func:`hevsim.core.assemble.specialise`
    initial_state : callable
        ``(vehicle, cycle_start_speed_m_s, initial_soc, packing) -> None``: fills ``packing.x0``
    summary : callable
        ``(vehicle, packing, x0, x1, status, audit) -> dict`` of the architecture's own figures
    audit_terms : tuple
        ``(name, state index, meaning)`` of the sinks its components book
    channels : tuple of str
        the log channels that mean something for it (the result keeps these)
    has_engine, has_battery : bool
        what the run's summary and the SOC correction can look for
    optional_tables : tuple of str
        further tables it reads when they are given
    unused_fields : tuple of str
        key paths of common tables it does not read (refused unless left at the default)
    fast_fidelity_refused : str
        why the fast fidelity (one fixed 4 ms step) cannot run it; empty when it can
    n_states : int
        the solvers integrate states ``0 .. n_states - 1`` (its components own none above), so
        states appended to the layout for another architecture cost this one nothing
    control : ControlInterface, optional
        the commands and sensors a user's controller gets; None: only its built-in
        controllers run it
    """

    name: str
    description: str
    required_tables: tuple[str, ...]
    components: tuple[Callable, ...]
    bindings: Callable[[Any], tuple[str, dict]]
    initial_state: Callable
    summary: Callable
    audit_terms: tuple[tuple[str, int, str], ...]
    channels: tuple[str, ...]
    has_engine: bool
    has_battery: bool
    optional_tables: tuple[str, ...] = ()
    unused_fields: tuple[str, ...] = ()
    fast_fidelity_refused: str = ""
    n_states: int = L.N_STATES
    control: ControlInterface | None = None

    def pack(self, vehicle) -> Packing:
        """The vehicle's components packed in order (the run's settings come on top)."""
        packing = Packing()
        for packer in self.components:
            packer(vehicle, packing)
        return packing

    def kernels(self, vehicle) -> SimpleNamespace:
        """The compiled loop for this vehicle's variant of the architecture."""
        variant, bindings = self.bindings(vehicle)
        bindings = {**bindings, "N_ACTIVE_STATES": self.n_states}
        return _compiled(variant, tuple(sorted(bindings.items(), key=lambda kv: kv[0])))


@cache
def _compiled(variant: str, bindings: tuple) -> SimpleNamespace:
    return specialise(variant, TEMPLATES, dict(bindings))


def set_tolerances(packing: Packing, *component_states) -> None:
    """The solver's absolute tolerances of the states the components own (about 1e-4 of each
    state's working range; ``STATES`` of each component's kernel module)."""
    for states in component_states:
        for index, atol in states:
            packing.atol[index] = atol


def pack_inverses(p: np.ndarray) -> None:
    """The reciprocals the plant multiplies by (a division costs several multiplications in
    the hot loop); a slot left at zero by an architecture gets a harmless 1."""
    for inverse, value in (
        (L.P_INV_TAU_THROTTLE, L.P_TAU_THROTTLE),
        (L.P_INV_TAU_RATIO, L.P_TAU_RATIO),
        (L.P_INV_TAU_CLUTCH, L.P_TAU_CLUTCH),
        (L.P_INV_TAU_BRAKE, L.P_TAU_BRAKE),
        (L.P_INV_TAU_ISA, L.P_TAU_ISA),
        (L.P_INV_TAU_BATTERY, L.P_TAU_BATTERY),
        (L.P_INV_INPUT_INERTIA, L.P_INPUT_INERTIA),
        (L.P_INV_EQUIVALENT_MASS, L.P_EQUIVALENT_MASS),
        (L.P_INV_WHEEL_RADIUS, L.P_WHEEL_RADIUS),
        (L.P_INV_BATTERY_CAPACITY, L.P_BATTERY_CAPACITY),
        (L.P_INV_SPEED_REG_ENGINE, L.P_SPEED_REG_ENGINE),
        (L.P_INV_SPEED_REG_VEHICLE, L.P_SPEED_REG_VEHICLE),
    ):
        p[inverse] = 1.0 / p[value] if p[value] != 0.0 else 1.0
