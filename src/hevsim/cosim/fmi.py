"""FMI 2.0 co-simulation: export hevsim's plant as an FMU, import a controller FMU.

Two directions, both over the step interface of :mod:`hevsim.cosim.step` (paper §4.2: a plant
integrated by its own solver between communication points, discrete controllers that hold their
outputs between ticks):

* **Export** — :func:`export_plant_fmu` packs a vehicle and a drive cycle into a co-simulation
  FMU (built with pythonfmu). Its inputs are the supervisory commands of
  :class:`~hevsim.cosim.Commands`, its outputs the :class:`~hevsim.cosim.Sensors`; the driver
  model (which reads the cycle) and the local controllers (ECU, MCU, BCU at 1 kHz, TCU at 8 ms)
  are inside the plant, as in the paper. Each ``fmi2DoStep`` advances the compiled plant with
  :meth:`hevsim.sim.stepping.SteppedRun.advance` by a whole number of 1 ms communication intervals.
* **Import** — :class:`FMUController` runs a controller FMU through FMPy as a
  :class:`~hevsim.cosim.SupervisoryController`, so ``hevsim.simulate(..., controller=...)``
  drives the compiled plant with it.

Names on the FMI side are the Python names, with one rule: a sensor whose name is also a
command's is suffixed ``_measured`` (``ratio`` -> ``ratio_measured``, ``isa_torque_n_m`` ->
``isa_torque_measured_n_m``), because an FMU cannot have an input and an output of one name.
See :data:`FMI_SENSOR_NAMES`.

A pythonfmu FMU has no solver of its own in C: its binary calls into the Python interpreter of
the process that loads it, so it runs where a Python with hevsim (and numpy, numba) is
importable — FMPy in the same environment, or any FMI master started from it.

References
----------
B. Cho, N. D. Vaughan, "Dynamic simulation model of a hybrid powertrain and controller using
co-simulation — Part I", Int. J. Automotive Technology, §4.2 (co-simulation, 1 ms
communication interval, 8 ms SCU).
Modelica Association, *Functional Mock-up Interface 2.0.4* (co-simulation, ``fmi2DoStep``).
"""

from __future__ import annotations

import ctypes
import json
import math
import re
import shutil
import sys
import tempfile
import weakref
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element

from ..cycles import DriveCycle, load_cycle
from ..errors import ConfigurationError, SimulationError, require
from ..sim import controller as _step
from ..sim.config import SimulationConfig
from ..sim.controller import (
    BOOL_COMMANDS,
    COMMAND_NAMES,
    REQUIRED_COMMANDS,
    ControllerError,
    Sensors,
)
from ..vehicles import VehicleConfig, load_vehicle

SENSOR_NAMES = tuple(f.name for f in fields(Sensors))

#: pythonfmu versions whose binary releases one reference it does not own at every
#: instantiation: ``findClass`` (PySlaveInstance.cpp, since 0.6.4 and still in 0.7.0) calls
#: ``Py_DECREF`` on the slave module's globals, which ``PyModule_GetDict`` only borrowed. After
#: a few instantiations the dict is freed while its module and functions still hold it, and the
#: process's heap is corrupted when they go (glibc aborts at exit: "corrupted double-linked
#: list"). A later version is assumed to have it too: the reference given back is then one too
#: many, which only keeps the module's dict alive.
PYTHONFMU_OVERRELEASE_SINCE = (0, 6, 4)


def pythonfmu_overreleases(generation_tool: str | None) -> bool:
    """Whether an FMU of this ``generationTool`` ("PythonFMU 0.7.0") has pythonfmu's binary
    that over-releases its slave module's globals at every instantiation."""
    found = re.fullmatch(r"\s*PythonFMU\s+(\d+)\.(\d+)\.(\d+)\S*\s*", generation_tool or "", re.I)
    return found is not None and tuple(map(int, found.groups())) >= PYTHONFMU_OVERRELEASE_SINCE


def give_back_pythonfmu_reference(namespace: dict) -> None:
    """Give the slave module's globals back the reference pythonfmu's ``findClass`` took
    (see :data:`PYTHONFMU_OVERRELEASE_SINCE`); once per instantiation."""
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


def _measured(name: str) -> str:
    """FMI name of a sensor named like a command: ``_measured`` before its unit suffix."""
    for suffix in ("_n_m",):
        if name.endswith(suffix):
            return name[: -len(suffix)] + "_measured" + suffix
    return name + "_measured"


#: FMI variable name of each sensor (a sensor named like a command gets ``_measured``:
#: ``ratio_measured``, ``isa_torque_measured_n_m``, ``gear_measured``)
FMI_SENSOR_NAMES: dict[str, str] = {
    name: _measured(name) if name in COMMAND_NAMES else name for name in SENSOR_NAMES
}


def plant_signals(vehicle: VehicleConfig) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(commands, sensors) of the plant FMU of ``vehicle``: its architecture's commands in
    the order it declares them, and the common sensors and its own in the order of
    :class:`~hevsim.cosim.Sensors`."""
    from ..architectures.base import COMMON_SENSORS

    control = vehicle.architecture.control
    offered = set(COMMON_SENSORS) | set(control.sensors)
    return control.command_names, tuple(n for n in SENSOR_NAMES if n in offered)


#: plant outputs beyond the sensors, for the master's bookkeeping: (unit, description)
PLANT_EXTRA_OUTPUTS: dict[str, tuple[str, str]] = {
    "fuel_mass_kg": ("kg", "fuel burnt since the start"),
    "distance_m": ("m", "distance driven since the start"),
    "reference_speed_m_s": ("m/s", "the cycle's speed at this time"),
}

#: the name the plant FMU's modelIdentifier and class carry
PLANT_MODEL_NAME = "HevsimPlant"
#: resource file with the plant FMU's settings
PLANT_META_FILE = "hevsim_plant.json"

# FMI 2.0 unit definitions: name in the tables of step.py -> (FMI name, SI base exponents)
_UNITS: dict[str, tuple[str, dict[str, int]]] = {
    "s": ("s", {"s": 1}),
    "m/s": ("m/s", {"m": 1, "s": -1}),
    "rad/s": ("rad/s", {"rad": 1, "s": -1}),
    "rad": ("rad", {"rad": 1}),
    "N m": ("N.m", {"kg": 1, "m": 2, "s": -2}),
    "V": ("V", {"kg": 1, "m": 2, "s": -3, "A": -1}),
    "W": ("W", {"kg": 1, "m": 2, "s": -3}),
    "kg": ("kg", {"kg": 1}),
    "m": ("m", {"m": 1}),
}


def _required_sets() -> dict[str, tuple[str, ...]]:
    """The required commands of each architecture that a controller of one's own can drive."""
    from ..architectures import ARCHITECTURES

    return {
        name: arch.control.required
        for name, arch in ARCHITECTURES.items()
        if arch.control is not None
    }


class FMUError(ControllerError):
    """A controller FMU that cannot be used, or failed during a run; names the FMU."""


def _signal_tables() -> tuple[dict[str, tuple[str, str]], dict[str, tuple[str, str]]]:
    """(unit, meaning) of every sensor and command, read from the tables of
    :mod:`hevsim.cosim.step` (one source of truth for names and units)."""
    sensors: dict[str, tuple[str, str]] = {}
    commands: dict[str, tuple[str, str]] = {}
    table = None
    for line in (_step.__doc__ or "").splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "sensor":
            table = sensors
        elif words[0] == "command":
            table = commands
        elif table is not None and len(words) >= 3 and re.fullmatch(r"\w+", words[0]):
            # the unit is one token, or "N m"
            if words[1] == "N" and words[2] == "m":
                unit, meaning = "N m", " ".join(words[3:])
            else:
                unit, meaning = words[1], " ".join(words[2:])
            table[words[0]] = (unit, meaning)
    for name in SENSOR_NAMES:
        sensors.setdefault(name, ("-", name.replace("_", " ")))
    for name in COMMAND_NAMES:
        commands.setdefault(name, ("-", name.replace("_", " ")))
    return sensors, commands


SENSOR_SIGNALS, COMMAND_SIGNALS = _signal_tables()


def fmi_unit(unit: str) -> str | None:
    """The FMI unit name of a unit of the signal tables (None for dimensionless)."""
    entry = _UNITS.get(unit)
    return None if entry is None else entry[0]


def add_initial_unknowns(root: Element) -> Element:
    """Add ``ModelStructure/InitialUnknowns`` to a model description (pythonfmu 0.7 omits it).

    FMI 2.0 (§2.2.8) lists there every output and calculated parameter whose ``initial`` is
    ``approx`` or ``calculated`` (the default for both), by 1-based index in ``ModelVariables``
    and in increasing order; no ``dependencies`` attribute means "may depend on all" (true of
    this plant).

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        ``fmiModelDescription`` as pythonfmu builds it.

    Returns
    -------
    The same element, changed in place.
    """
    variables = root.find("ModelVariables")
    structure = root.find("ModelStructure")
    if variables is None or structure is None or structure.find("InitialUnknowns") is not None:
        return root
    indices = [
        i
        for i, var in enumerate(variables.findall("ScalarVariable"), start=1)
        if var.get("causality") in ("output", "calculatedParameter")
        and var.get("initial", "calculated") in ("approx", "calculated")
    ]
    if indices:
        unknowns = Element("InitialUnknowns")
        for i in indices:
            unknowns.append(Element("Unknown", {"index": str(i)}))
        # schema order: Outputs, Derivatives, InitialUnknowns
        children = list(structure)
        at = max(
            (k + 1 for k, c in enumerate(children) if c.tag in ("Outputs", "Derivatives")),
            default=0,
        )
        structure.insert(at, unknowns)
    return root


def add_unit_definitions(root: Element, units: Mapping[str, str | None]) -> Element:
    """Add ``unit`` attributes and a ``UnitDefinitions`` element to a model description.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        ``fmiModelDescription`` as pythonfmu builds it (pythonfmu 0.7 writes no units).
    units : mapping of variable name -> FMI unit name (None: dimensionless)

    Returns
    -------
    The same element, changed in place.
    """
    used = []
    for var in root.iter("ScalarVariable"):
        unit = units.get(var.get("name", ""))
        real = var.find("Real")
        if unit is not None and real is not None:
            real.set("unit", unit)
            if unit not in used:
                used.append(unit)
    if used:
        definitions = Element("UnitDefinitions")
        exponents = {fmi: base for fmi, base in _UNITS.values()}
        for unit in used:
            element = Element("Unit", {"name": unit})
            element.append(Element("BaseUnit", {k: str(v) for k, v in exponents[unit].items()}))
            definitions.append(element)
        # FMI 2.0 schema order: UnitDefinitions comes first, right after CoSimulation
        children = list(root)
        at = next((i + 1 for i, c in enumerate(children) if c.tag == "CoSimulation"), 0)
        root.insert(at, definitions)
    return root


# --------------------------------------------------------------------------------------------
# The plant, advanced between external supervisory ticks


class PlantStepper:
    """The compiled plant and local controllers of one run, advanced by an external master.

    The plant pauses at each communication point the master asks for, right after the driver
    model has stepped, exactly where ``simulate(..., controller=...)`` calls a Python
    controller: with a step equal to the controller's period, the two runs are the same to the
    last digit.

    Parameters
    ----------
    vehicle : VehicleConfig, built-in name or TOML path
    cycle : DriveCycle, built-in name or CSV path
    config : SimulationConfig, optional (default: 1 ms communication interval)
    name : str
        Named in the errors about bad commands.
    """

    def __init__(
        self,
        vehicle: VehicleConfig | str | Path,
        cycle: DriveCycle | str | Path,
        config: SimulationConfig | None = None,
        name: str = "FMU inputs",
    ) -> None:
        from ..sim.pack import new_run_arrays, pack
        from ..sim.stepping import SteppedRun, check_steppable

        self.vehicle = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
        self.cycle = cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)
        self.config = config or SimulationConfig(soc_correction="none", on_trace_miss="ignore")
        self.name = name
        run = self.run = pack(self.vehicle, self.cycle, self.config)
        check_steppable(run, "the plant FMU")
        self.dt_s = run.dt_s
        self.stepped = SteppedRun(run, new_run_arrays(run))
        self._segment(0)  # pauses at t = 0, the driver stepped: the first sensors are ready
        self.sensors = self._read()

    @property
    def step_index(self) -> int:
        """Communication step of the current point."""
        return self.stepped.step_index

    @property
    def x(self):
        """The plant's state now."""
        return self.stepped.x

    @property
    def time_s(self) -> float:
        """Time of the current communication point [s]."""
        return self.stepped.time_s

    @property
    def end_time_s(self) -> float:
        """Duration of the cycle [s]."""
        return self.run.duration_s

    def _segment(self, target: int) -> None:
        # In external mode the SCU period only sets where the loop pauses: a period equal to
        # the target step pauses there and nowhere before it.
        try:
            self.stepped.advance(pause_every=target)
        except SimulationError as exc:
            raise SimulationError(f"{self.vehicle.name} on {self.cycle.name}: {exc}") from None
        if not self.stepped.done and self.step_index != target:  # pragma: no cover
            raise SimulationError(
                f"the plant paused at step {self.step_index}, expected step {target}"
            )

    def _read(self) -> Sensors:
        return _step.read_sensors(self.stepped)

    def advance(
        self,
        commands: Mapping[str, Any],
        step_size_s: float,
        current_time_s: float | None = None,
    ) -> Sensors:
        """Hold ``commands`` for ``step_size_s`` and return the sensors at the end.

        Parameters
        ----------
        commands : mapping of command name -> value (see :class:`~hevsim.cosim.Commands`)
        step_size_s : float
            [s] a whole multiple of the communication interval (1 ms by default).
        current_time_s : float, optional
            [s] the master's time; checked against the plant's.

        Raises
        ------
        ConfigurationError
            a step that is not a whole multiple of the communication interval, a time that is
            not the plant's, or a step past the end of the cycle.
        ControllerError
            a missing, non-finite or out-of-range command (named, with the time).
        SimulationError
            a plant state that became non-finite.
        """
        dt = self.dt_s
        h = float(step_size_s)
        k = round(h / dt) if math.isfinite(h) else 0
        if k < 1 or abs(k * dt - h) > 1e-9 * max(1.0, h):
            raise ConfigurationError(
                f"communication step {h:g} s is not a whole multiple of the plant's "
                f"communication interval {dt:g} s"
            )
        t = self.time_s
        if current_time_s is not None and abs(float(current_time_s) - t) > 1e-6 * dt + 1e-12 * t:
            raise ConfigurationError(
                f"the master's time {current_time_s:.6f} s is not the plant's {t:.6f} s "
                "(steps must follow one another, without rollback)"
            )
        target = self.step_index + k
        if target > self.run.n_steps:
            raise ConfigurationError(
                f"a step of {h:g} s from t = {t:.3f} s goes past the end of {self.cycle.name} "
                f"at {self.end_time_s:.3f} s"
            )
        _step.write_commands(self.stepped, self.name, t, dict(commands), self.sensors)
        self._segment(target)
        self.sensors = self._read()
        return self.sensors

    def outputs(self) -> dict[str, float]:
        """The FMU's output values: the sensors under their FMI names, and the extras."""
        sensors = plant_signals(self.vehicle)[1]
        out = {FMI_SENSOR_NAMES[n]: float(getattr(self.sensors, n)) for n in sensors}
        out.update(self.stepped.outputs())
        return out

    @classmethod
    def from_resources(cls, folder: str | Path, name: str = "FMU inputs") -> PlantStepper:
        """The plant described by an exported FMU's resources folder."""
        folder = Path(folder)
        meta = json.loads((folder / PLANT_META_FILE).read_text(encoding="utf-8"))
        vehicle = load_vehicle(folder / meta["vehicle_file"])
        if meta.get("cycle_file"):
            from ..cycles.csvfile import read_cycle_csv

            cycle = read_cycle_csv(folder / meta["cycle_file"], name=meta["cycle_name"])
        else:
            cycle = load_cycle(meta["cycle_name"])
        config = SimulationConfig(**meta["config"])
        return cls(vehicle, cycle, config, name=name)


# --------------------------------------------------------------------------------------------
# Export


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ConfigurationError(f"cannot write {type(value).__name__} {value!r} to a vehicle file")


def vehicle_to_toml(vehicle: VehicleConfig) -> str:
    """A vehicle file (TOML) that loads back to ``vehicle`` (values only, no comments)."""

    def table(prefix: str, data: Mapping[str, Any], lines: list[str]) -> None:
        scalars = {k: v for k, v in data.items() if not isinstance(v, Mapping) and v is not None}
        if prefix:
            lines.append(f"\n[{prefix}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in scalars.items())
        for k, v in data.items():
            if isinstance(v, Mapping):
                table(f"{prefix}.{k}" if prefix else k, v, lines)

    lines = ["# written by hevsim.cosim.fmi from a VehicleConfig"]
    table("", vehicle.model_dump(), lines)
    return "\n".join(lines) + "\n"


def _vehicle_text(vehicle: VehicleConfig | str | Path) -> tuple[str, VehicleConfig]:
    """The vehicle file's own text (with its comments and sources) and the vehicle."""
    if isinstance(vehicle, VehicleConfig):
        return vehicle_to_toml(vehicle), vehicle
    loaded = load_vehicle(vehicle)
    from ..vehicles import vehicle_names

    if str(vehicle) in vehicle_names():
        from importlib import resources

        text = resources.files("hevsim.vehicles").joinpath(f"{vehicle}.toml").read_text()
    else:
        text = Path(vehicle).read_text(encoding="utf-8")
    return text, loaded


def _cycle_csv(cycle: DriveCycle) -> str:
    """The cycle as a CSV hevsim reads back to the same floats (repr round-trips)."""
    lines = [f"# {cycle.source or cycle.name}".replace("\n", " ")]
    grade = cycle.grade_rad
    lines.append("time_s,speed_m_s" + (",grade_rad" if grade is not None else ""))
    for i, (t, v) in enumerate(zip(cycle.time_s, cycle.speed_m_s, strict=True)):
        row = f"{float(t)!r},{float(v)!r}"
        if grade is not None:
            row += f",{float(grade[i])!r}"
        lines.append(row)
    return "\n".join(lines) + "\n"


def export_plant_fmu(
    out: str | Path = "hev_plant.fmu",
    vehicle: VehicleConfig | str | Path = "hev",
    cycle: DriveCycle | str | Path = "ftp75",
    *,
    period_s: float = 0.008,
    config: SimulationConfig | None = None,
) -> Path:
    """Build a co-simulation FMU (FMI 2.0, pythonfmu) of the plant of ``vehicle`` on ``cycle``.

    Parameters
    ----------
    out : str or Path
        The ``.fmu`` file to write (its folder is created).
    vehicle : VehicleConfig, built-in name or TOML path
        Embedded in the FMU's resources as a vehicle file (a file's own text, comments kept).
    cycle : DriveCycle, built-in name or CSV path
        A built-in cycle is embedded by name; any other is written to the resources as CSV.
    period_s : float
        [s] default communication step of the FMU (``DefaultExperiment.stepSize``): the
        supervisory controller's period, 8 ms as the paper's SCU. Any whole multiple of the
        communication interval is accepted at run time.
    config : SimulationConfig, optional
        Integration settings of the plant (1 ms communication interval by default).

    Returns
    -------
    Path of the written FMU.

    Raises
    ------
    ConfigurationError
        a period that is not a whole multiple of the communication interval, or a vehicle
        whose rates are not.
    VehicleFileError, CycleFileError
        from loading the vehicle or the cycle.

    Notes
    -----
    The FMU's binary is pythonfmu's: it calls the Python interpreter of the process that
    loads it, so that Python must have hevsim installed.
    """
    require("pythonfmu", "fmi", "FMU export")
    from pythonfmu import FmuBuilder

    from ..cycles.standard import canonical_name
    from ..sim.pack import controller_periods

    config = config or SimulationConfig(soc_correction="none", on_trace_miss="ignore")
    text, vehicle_cfg = _vehicle_text(vehicle)
    if vehicle_cfg.architecture.control is None:
        raise ConfigurationError(
            f"vehicle {vehicle_cfg.name!r}: architecture {vehicle_cfg.architecture_name!r} "
            "declares no commands for a controller of one's own (Architecture.control); run it "
            "with its built-in controllers"
        )
    builtin_cycle = isinstance(cycle, str) and canonical_name(cycle) is not None
    cycle_obj = cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)
    dt = config.communication_interval_s
    controller_periods(vehicle_cfg, dt, config.fidelity)  # the vehicle's rates, refused early
    n = round(period_s / dt) if period_s > 0 else 0
    if n < 1 or abs(n * dt - period_s) > 1e-9 * max(1.0, period_s):
        raise ConfigurationError(
            f"period_s = {period_s:g} s is not a whole multiple of the communication interval "
            f"{dt:g} s"
        )
    n_steps = round(cycle_obj.duration_s / dt)
    commands, sensors = plant_signals(vehicle_cfg)
    control = vehicle_cfg.architecture.control
    meta = {
        "vehicle_name": vehicle_cfg.name,
        "architecture": vehicle_cfg.architecture_name,
        "commands": list(commands),
        "command_defaults": dict(control.defaults),
        "sensors": list(sensors),
        "vehicle_file": "vehicle.toml",
        "cycle_name": canonical_name(cycle) if builtin_cycle else cycle_obj.name,
        "cycle_file": None if builtin_cycle else "cycle.csv",
        "period_s": n * dt,
        "stop_time_s": n_steps * dt,
        "config": config.model_dump(),
        "hevsim_version": _version(),
        # the FMU's binary is this pythonfmu's; its slave balances what the binary releases
        "generation_tool": f"PythonFMU {_pythonfmu_version()}",
    }
    out = Path(out)
    if out.suffix.lower() != ".fmu":
        raise ConfigurationError(f"{out}: an FMU file name must end in .fmu")
    out.parent.mkdir(parents=True, exist_ok=True)
    slave_source = Path(__file__).with_name("fmu_plant_slave.py")
    module = "hevsim_plant_slave"
    with tempfile.TemporaryDirectory(prefix="hevsim_fmu_") as tmp:
        tmp = Path(tmp)
        script = tmp / f"{module}.py"
        shutil.copyfile(slave_source, script)
        resources = tmp / "resources"
        resources.mkdir()
        (resources / PLANT_META_FILE).write_text(json.dumps(meta, indent=2), encoding="utf-8")
        (resources / "vehicle.toml").write_text(text, encoding="utf-8")
        if not builtin_cycle:
            (resources / "cycle.csv").write_text(_cycle_csv(cycle_obj), encoding="utf-8")
        files = sorted(resources.iterdir())
        _build(FmuBuilder, script, out, files, module)
    return out


def _build(builder, script: Path, out: Path, files, module: str) -> None:
    """Run pythonfmu's builder and undo what it leaves in this process (a sys.path entry and
    the imported script)."""
    path_before = list(sys.path)
    try:
        builder.build_FMU(script, dest=out, project_files=files)
    finally:
        sys.path[:] = path_before
        sys.modules.pop(module, None)


def _pythonfmu_version() -> str:
    from pythonfmu import __version__

    return __version__


def _version() -> str:
    from .. import __version__

    return __version__


def plant_units() -> dict[str, str | None]:
    """FMI unit of every variable of the plant FMU."""
    units = {name: fmi_unit(COMMAND_SIGNALS[name][0]) for name in COMMAND_NAMES}
    for name in SENSOR_NAMES:
        units[FMI_SENSOR_NAMES[name]] = fmi_unit(SENSOR_SIGNALS[name][0])
    for name, (unit, _) in PLANT_EXTRA_OUTPUTS.items():
        units[name] = fmi_unit(unit)
    units["communication_interval_s"] = "s"
    units["controller_period_s"] = "s"
    return units


# --------------------------------------------------------------------------------------------
# Import


class FMUController:
    """A controller FMU (FMI 2.0 co-simulation) as a supervisory controller, through FMPy.

    The FMU's inputs must be sensors (under their FMI names, :data:`FMI_SENSOR_NAMES`); its
    outputs are read as commands by name: ``engine_torque_n_m``, ``ratio`` and
    ``brake_torque_n_m`` are required, ``isa_torque_n_m``, ``clutch``, ``fuel_on`` and
    ``engine_on`` optional (their defaults otherwise). Other outputs are ignored.

    At each tick at time ``t`` the sensors are set as inputs, ``fmi2DoStep(t, period_s)`` is
    called and the outputs are the commands held until the next tick: the FMU computes its
    outputs for the step inside ``doStep`` from the inputs set at ``t`` (a discrete controller
    with direct feedthrough, as the built-in SCU).

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    period_s : float, optional
        [s] the controller's period; by default the FMU's ``DefaultExperiment.stepSize``, or
        8 ms (the paper's SCU) when it has none. Must be a whole multiple of the communication
        interval (checked when the run starts).
    start_values : mapping, optional
        Values of the FMU's parameters, set before its initialization.
    name : str, optional
        Named in errors; by default ``"FMU <file name>"``.

    Raises
    ------
    FMUError
        a missing file, not an FMI 2.0 co-simulation FMU, an input that is not a sensor, a
        missing required output or an output of the wrong type (naming the FMU and the signal).
    """

    def __init__(
        self,
        path: str | Path,
        period_s: float | None = None,
        *,
        start_values: Mapping[str, Any] | None = None,
        name: str | None = None,
    ) -> None:
        require("fmpy", "fmi", "An FMU controller")
        from fmpy import read_model_description

        self.path = Path(path)
        label = self.path.name
        self.name = name or f"FMU {label}"
        if not self.path.is_file():
            raise FMUError(f"controller FMU {str(self.path)!r}: no such file")
        try:
            md = read_model_description(str(self.path), validate=False)
        except Exception as exc:
            raise FMUError(f"controller FMU {label!r} cannot be read: {exc}") from None
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise FMUError(
                f"controller FMU {label!r}: expected an FMI 2.0 co-simulation FMU, got FMI "
                f"{md.fmiVersion} {'co-simulation' if md.coSimulation else 'model exchange'}"
            )
        self.model_description = md
        by_name = {v.name: v for v in md.modelVariables}
        sensor_of = {fmi: field for field, fmi in FMI_SENSOR_NAMES.items()}
        inputs = [v for v in md.modelVariables if v.causality == "input"]
        for v in inputs:
            if v.name not in sensor_of:
                raise FMUError(
                    f"controller FMU {label!r}: input {v.name!r} is not a hevsim sensor; "
                    f"sensors: {', '.join(FMI_SENSOR_NAMES.values())}"
                )
            if v.type != "Real":
                raise FMUError(
                    f"controller FMU {label!r}: input {v.name!r} must be Real, it is {v.type}"
                )
        self.inputs = tuple(sensor_of[v.name] for v in inputs)
        self._input_vrs = [v.valueReference for v in inputs]
        outputs = {}
        for command in COMMAND_NAMES:
            v = by_name.get(command)
            if v is None or v.causality != "output":
                continue
            allowed = (
                ("Boolean", "Integer", "Real")
                if command in BOOL_COMMANDS
                else ("Integer", "Real")
                if command == "gear"
                else ("Real",)
            )
            if v.type not in allowed:
                raise FMUError(
                    f"controller FMU {label!r}: output {command!r} must be "
                    f"{' or '.join(allowed)}, it is {v.type}"
                )
            outputs[command] = v
        if not any(set(req) <= set(outputs) for req in _required_sets().values()):
            missing = [c for c in REQUIRED_COMMANDS if c not in outputs]
            others = "; ".join(
                f"{arch}: {', '.join(req)}" for arch, req in _required_sets().items()
            )
            raise FMUError(
                f"controller FMU {label!r} has no output {missing[0]!r}; a controller "
                f"FMU must output {', '.join(REQUIRED_COMMANDS)} "
                f"(units: {', '.join(COMMAND_SIGNALS[c][0] for c in REQUIRED_COMMANDS)}), or "
                f"the required commands of another architecture ({others})"
            )
        self.outputs = tuple(outputs)
        self._accepted = set(self.outputs)
        self._real_out = [(c, v.valueReference) for c, v in outputs.items() if v.type == "Real"]
        self._int_out = [(c, v.valueReference) for c, v in outputs.items() if v.type == "Integer"]
        self._bool_out = [(c, v.valueReference) for c, v in outputs.items() if v.type == "Boolean"]
        self._start = {}
        for key, value in (start_values or {}).items():
            v = by_name.get(key)
            if v is None or v.causality not in ("parameter", "input"):
                raise FMUError(f"controller FMU {label!r}: no parameter {key!r} to set")
            self._start[key] = (v, value)
        if period_s is None:
            step = md.defaultExperiment.stepSize if md.defaultExperiment else None
            period_s = float(step) if step is not None and float(step) > 0 else 0.008
        self.period_s = float(period_s)
        self._unzipped: str | None = None
        self._pythonfmu_module: str | None = None
        self._fmu = None
        self._messages: list[str] = []
        self._finalizer = None

    # --- the FMU's life
    def _logger(self, component, instance, status, category, message) -> None:
        label = ["ok", "warning", "discard", "error", "fatal", "pending"][min(int(status), 5)]
        self._messages.append(f"[{label}] {message.decode('utf-8', 'replace')}")

    def _call(self, what: str, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:
            log = "; ".join(m.replace("\n", " | ") for m in self._messages[-5:])
            raise FMUError(
                f"controller FMU {self.path.name!r}: {what} failed: {exc}"
                + (f" — the FMU said: {log}" if log else "")
            ) from None

    def reset(self, vehicle: Any, cycle: Any) -> None:
        """Instantiate and initialise the FMU (a fresh instance for every run); its outputs
        that ``vehicle``'s architecture takes are its commands."""
        import fmpy.fmi2 as fmi2
        from fmpy import extract

        control = vehicle.architecture.control if hasattr(vehicle, "architecture") else None
        if control is not None:
            missing = [c for c in control.required if c not in self.outputs]
            if missing:
                raise FMUError(
                    f"controller FMU {self.path.name!r} has no output {missing[0]!r}; "
                    f"architecture {vehicle.architecture_name!r} requires "
                    f"{', '.join(control.required)}"
                )
            self._accepted = set(control.command_names)
        else:
            self._accepted = set(self.outputs)

        self.close()
        if self._unzipped is None:
            self._unzipped = extract(str(self.path))
            self._finalizer = weakref.finalize(self, shutil.rmtree, self._unzipped, True)
            self._pythonfmu_module = self._overreleasing_slave_module()
        md = self.model_description
        callbacks = fmi2.fmi2CallbackFunctions()
        callbacks.logger = fmi2.fmi2CallbackLoggerTYPE(self._logger)
        callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        self._callbacks = callbacks  # kept alive as long as the instance
        self._messages.clear()
        fmu = fmi2.FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipped,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=re.sub(r"\W", "_", self.path.stem) or "controller",
        )
        try:
            self._call("instantiation", fmu.instantiate, False, callbacks, True)
        finally:
            self._balance_pythonfmu()
        self._fmu = fmu
        self._call("fmi2SetupExperiment", fmu.setupExperiment, None, 0.0)
        self._call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        for key, (v, value) in self._start.items():
            setter = {
                "Real": fmu.setReal,
                "Integer": fmu.setInteger,
                "Boolean": fmu.setBoolean,
                "String": fmu.setString,
            }[v.type]
            self._call(f"setting {key!r}", setter, [v.valueReference], [value])
        self._call("fmi2ExitInitializationMode", fmu.exitInitializationMode)

    def _overreleasing_slave_module(self) -> str | None:
        """The slave module of a pythonfmu FMU whose binary over-releases it
        (:data:`PYTHONFMU_OVERRELEASE_SINCE`), named in its resources; None for any other."""
        if not pythonfmu_overreleases(self.model_description.generationTool):
            return None
        try:
            return (Path(self._unzipped) / "resources" / "slavemodule.txt").read_text().strip()
        except OSError:
            return None

    def _balance_pythonfmu(self) -> None:
        """After an instantiation in this process: give the slave module the reference
        pythonfmu's binary took."""
        module = sys.modules.get(self._pythonfmu_module or "")
        if module is not None:  # imported: findClass went on to release the reference
            give_back_pythonfmu_reference(module.__dict__)

    def step(self, sensors: Sensors) -> dict[str, Any]:
        """Set the sensors, step the FMU over one period and return its commands."""
        fmu = self._fmu
        if fmu is None:
            raise FMUError(f"controller FMU {self.path.name!r}: step() before reset()")
        if self._input_vrs:
            fmu.setReal(self._input_vrs, [getattr(sensors, n) for n in self.inputs])
        self._call(
            f"fmi2DoStep at t = {sensors.time_s:.3f} s", fmu.doStep, sensors.time_s, self.period_s
        )
        out: dict[str, Any] = {}
        if self._real_out:
            values = fmu.getReal([vr for _, vr in self._real_out])
            out.update(zip((c for c, _ in self._real_out), values, strict=True))
        if self._int_out:
            values = fmu.getInteger([vr for _, vr in self._int_out])
            out.update(zip((c for c, _ in self._int_out), values, strict=True))
        if self._bool_out:
            values = fmu.getBoolean([vr for _, vr in self._bool_out])
            out.update(zip((c for c, _ in self._bool_out), values, strict=True))
        for key in BOOL_COMMANDS:
            if key in out:
                out[key] = bool(float(out[key]) > 0.5)
        return {k: v for k, v in out.items() if k in self._accepted}

    def close(self) -> None:
        """Terminate and free the FMU instance (the unzipped files stay until ``self`` goes)."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:
                fmu.terminate()
            except Exception:  # an FMU that failed may refuse to terminate; free it anyway
                pass
            finally:
                fmu.freeInstance()

    def __enter__(self) -> FMUController:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
        if self._finalizer is not None:
            self._finalizer()

    def __repr__(self) -> str:
        return (
            f"FMUController({str(self.path)!r}, period_s={self.period_s:g}, "
            f"inputs={list(self.inputs)}, outputs={list(self.outputs)})"
        )
