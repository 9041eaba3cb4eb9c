"""The pythonfmu slave of hevsim's plant FMU (copied into the FMU by
:func:`hevsim.cosim.fmi.export_plant_fmu`; not imported by hevsim itself).

The slave is thin: the vehicle file, the cycle and the settings are in the FMU's resources, and
the stepping is :class:`hevsim.cosim.fmi.PlantStepper` of the hevsim installed in the Python that
loads the FMU (pythonfmu's binary calls the host process's interpreter).
"""

from __future__ import annotations

import json
from pathlib import Path
from urllib.parse import unquote, urlparse

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu import String as FmiString
from pythonfmu.enums import Fmi2Status

try:
    from hevsim.cosim import fmi as _fmi
except ImportError as exc:  # pragma: no cover - only in a host without hevsim
    raise ImportError(
        "this FMU is hevsim's plant: it runs in a Python with hevsim installed "
        f"(pip install hevsim) — {exc}"
    ) from exc


def _folder(resources: str | None) -> Path:
    text = resources or "."
    if text.startswith("file:"):
        text = unquote(urlparse(text).path)
    return Path(text)


class HevsimPlant(Fmi2Slave):
    """hevsim plant: vehicle, driver on its cycle, local controllers; SCU commands in."""

    author = "hevsim"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        folder = _folder(self.resources)
        self._folder = folder
        meta = json.loads((folder / _fmi.PLANT_META_FILE).read_text(encoding="utf-8"))
        self._meta = meta
        if _fmi.pythonfmu_overreleases(meta.get("generation_tool")):
            # the binary that instantiates this class released a reference to this module's
            # globals it did not own (hevsim.cosim.fmi.PYTHONFMU_OVERRELEASE_SINCE)
            _fmi.give_back_pythonfmu_reference(globals())
        self.description = (
            f"hevsim plant: {meta['vehicle_name']} on {meta['cycle_name']}; inputs: supervisory "
            "commands, outputs: sensors (see hevsim docs/cosim.md)"
        )
        self.default_experiment = DefaultExperiment(
            start_time=0.0, stop_time=meta["stop_time_s"], step_size=meta["period_s"]
        )
        self._plant = None
        # the architecture's commands, at their defaults (a required one starts at zero)
        defaults = meta["command_defaults"]
        self._inputs = {
            name: (
                bool(defaults.get(name, 1.0))
                if name in _fmi.BOOL_COMMANDS
                else float(defaults.get(name, 0.0))
            )
            for name in meta["commands"]
        }
        units = _fmi.plant_units()
        for name in meta["commands"]:
            unit, meaning = _fmi.COMMAND_SIGNALS[name]
            kind = Boolean if isinstance(self._inputs[name], bool) else Real
            self.register_variable(
                kind(
                    name,
                    causality=Fmi2Causality.input,
                    variability=Fmi2Variability.discrete
                    if kind is Boolean
                    else Fmi2Variability.continuous,
                    description=f"[{unit}] {meaning}",
                    getter=lambda n=name: self._inputs[n],
                    setter=lambda v, n=name: self._inputs.__setitem__(n, v),
                ),
                nested=False,
            )
        self._outputs = dict.fromkeys(units, 0.0)
        for name in meta["sensors"]:
            unit, meaning = _fmi.SENSOR_SIGNALS[name]
            self._output(_fmi.FMI_SENSOR_NAMES[name], f"[{unit}] {meaning}")
        for name, (unit, meaning) in _fmi.PLANT_EXTRA_OUTPUTS.items():
            self._output(name, f"[{unit}] {meaning}")
        air = meta["config"].get("ambient", {"temperature_c": 20.0, "pressure_kpa": 101.325})
        soak = meta["config"].get("initial_temperature_c")
        fixed = [
            ("communication_interval_s", meta["config"]["communication_interval_s"], "[s] plant"),
            ("controller_period_s", meta["period_s"], "[s] default communication step"),
            ("ambient_temperature_c", air["temperature_c"], "[°C] ambient air"),
            ("ambient_pressure_kpa", air["pressure_kpa"], "[kPa] ambient pressure"),
        ]
        if soak is not None:  # a hot start has no soak temperature
            fixed.append(("initial_temperature_c", soak, "[°C] cold start: soaked at"))
        for name, value, text in fixed:
            self.register_variable(
                Real(
                    name,
                    causality=Fmi2Causality.calculatedParameter,
                    variability=Fmi2Variability.fixed,
                    description=text,
                    getter=lambda v=value: v,
                ),
                nested=False,
            )
        for name, value in (("vehicle", meta["vehicle_name"]), ("cycle", meta["cycle_name"])):
            self.register_variable(
                FmiString(
                    name,
                    causality=Fmi2Causality.calculatedParameter,
                    variability=Fmi2Variability.fixed,
                    description=f"{name} embedded in the resources",
                    getter=lambda v=value: v,
                ),
                nested=False,
            )

    def _output(self, name: str, description: str) -> None:
        self.register_variable(
            Real(
                name,
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous,
                description=description,
                getter=lambda n=name: self._outputs[n],
            ),
            nested=False,
        )

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        _fmi.add_initial_unknowns(root)  # FMI 2.0 requires it; pythonfmu 0.7 leaves it out
        return _fmi.add_unit_definitions(root, _fmi.plant_units())

    # Nothing may raise out of these methods: pythonfmu 0.7's C++ error path corrupts the
    # host interpreter (a segfault later). Errors are logged and doStep returns False.
    def exit_initialization_mode(self):
        try:
            self._plant = _fmi.PlantStepper.from_resources(
                self._folder, name=f"inputs of FMU {self.instance_name}"
            )
        except Exception as exc:
            self._setup_error = f"hevsim plant could not be set up: {type(exc).__name__}: {exc}"
            self.log(self._setup_error, Fmi2Status.error)
            return
        self._outputs.update(self._plant.outputs())

    def do_step(self, current_time, step_size):
        if self._plant is None:
            self.log(
                getattr(self, "_setup_error", "doStep before the end of initialization"),
                Fmi2Status.error,
            )
            return False
        try:
            self._plant.advance(self._inputs, step_size, current_time)
        except Exception as exc:
            self.log(f"{type(exc).__name__}: {exc}", Fmi2Status.error)
            return False
        self._outputs.update(self._plant.outputs())
        return True
