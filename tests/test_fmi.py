"""FMI 2.0 co-simulation: the plant exported as an FMU and driven by FMPy, a controller FMU
imported and run against the compiled plant, the command line, and every error case.

Both directions are expected to reproduce ``simulate(..., controller=<same rule>)`` to the last
digit: the plant FMU pauses at the same communication points, with the same compiled code, as the
step interface does, and every signal crosses FMI as an IEEE double (booleans as booleans).
"""

from __future__ import annotations

import json
import math
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from typer.testing import CliRunner

import hevsim
from hevsim.cosim import Sensors
from hevsim.cosim.fmi import (
    FMI_SENSOR_NAMES,
    PLANT_META_FILE,
    SENSOR_NAMES,
    FMUController,
    FMUError,
    PlantStepper,
    export_plant_fmu,
    plant_signals,
    vehicle_to_toml,
)
from hevsim.cosim.fmi_cli import fmu_app
from hevsim.cosim.step import ControllerError
from hevsim.errors import ConfigurationError

CONFIG = hevsim.SimulationConfig(soc_correction="none", on_trace_miss="ignore")

#: the commands of the IVT vehicles, as the paper's SCU gives them (§4.2)
IVT_COMMANDS = (
    "engine_torque_n_m",
    "ratio",
    "brake_torque_n_m",
    "isa_torque_n_m",
    "clutch",
    "fuel_on",
    "engine_on",
)

# The rule both the Python controller and the controller FMU run (Recorder of test_cosim.py,
# with the ISA charging a little): engine speed held near 150 rad/s through the ratio.
RULE = """
def rule(k, acc, v, full_load, brake_demand, isa_min):
    ratio = min(3.4, k * (v + 0.05 * acc) / 150.0)
    engine = min(full_load, 20.0 + 300.0 * acc)
    return engine, ratio, brake_demand, max(isa_min, -10.0)
"""
_namespace: dict = {}
exec(RULE, _namespace)
rule = _namespace["rule"]


class PythonRule:
    """The rule as a plain Python supervisory controller."""

    name = "python rule"

    def __init__(self, period_s: float = 0.008) -> None:
        self.period_s = period_s

    def reset(self, vehicle, cycle):
        self.k = vehicle.ivt.final_drive_ratio / vehicle.body.wheel_radius_m

    def step(self, s: Sensors):
        engine, ratio, brake, isa = rule(
            self.k,
            s.accelerator_pedal,
            s.vehicle_speed_m_s,
            s.engine_full_load_n_m,
            s.brake_torque_demand_n_m,
            s.isa_torque_min_n_m,
        )
        return {
            "engine_torque_n_m": engine,
            "ratio": ratio,
            "brake_torque_n_m": brake,
            "isa_torque_n_m": isa,
        }


@pytest.fixture(scope="module")
def hev():
    return hevsim.load_vehicle("hev")


# ------------------------------------------------------------------------------------------
# export: the plant FMU driven by FMPy


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory, short_cycle):
    return export_plant_fmu(tmp_path_factory.mktemp("plant") / "hev_plant.fmu", "hev", short_cycle)


class PlantSession:
    """The plant FMU through FMPy's FMU2Slave, with its log messages collected."""

    def __init__(self, path: Path) -> None:
        import fmpy.fmi2 as fmi2

        self.md = read_model_description(str(path), validate=True)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[str] = []
        cb = fmi2.fmi2CallbackFunctions()
        cb.logger = fmi2.fmi2CallbackLoggerTYPE(
            lambda c, n, status, cat, msg: self.messages.append(msg.decode())
        )
        cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        self.callbacks = cb
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="plant",
        )
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        # the sensors this plant's architecture offers, in the order of Sensors
        self.sensor_names = [n for n in SENSOR_NAMES if FMI_SENSOR_NAMES[n] in self.vr]
        self.sensor_vrs = [self.vr[FMI_SENSOR_NAMES[n]] for n in self.sensor_names]

    def sensors(self) -> Sensors:
        values = self.fmu.getReal(self.sensor_vrs)
        return Sensors(**dict(zip(self.sensor_names, values, strict=True)))

    def set(self, commands: dict) -> None:
        self.fmu.setReal([self.vr[k] for k in commands], [float(v) for v in commands.values()])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_plant_fmu_model_description(plant_fmu, hev):
    commands, sensors = plant_signals(hev)
    assert commands == IVT_COMMANDS and len(sensors) == 17
    md = read_model_description(str(plant_fmu), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "HevsimPlant"
    assert float(md.defaultExperiment.stepSize) == pytest.approx(0.008)
    assert float(md.defaultExperiment.stopTime) == pytest.approx(60.0)
    by_name = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert inputs == list(commands)
    assert outputs[: len(sensors)] == [FMI_SENSOR_NAMES[n] for n in sensors]
    assert {"fuel_mass_kg", "distance_m", "reference_speed_m_s"} <= set(outputs)
    assert "ratio_measured" in outputs and "isa_torque_measured_n_m" in outputs
    assert by_name["engine_torque_n_m"].unit == "N.m"
    assert by_name["vehicle_speed_m_s"].unit == "m/s"
    assert by_name["engine_speed_rad_s"].unit == "rad/s"
    assert by_name["battery_voltage_v"].unit == "V"
    assert by_name["ratio"].unit is None  # dimensionless
    assert by_name["fuel_on"].type == "Boolean" and by_name["clutch"].start == "1"
    assert "[N m]" in by_name["brake_torque_n_m"].description
    with zipfile.ZipFile(plant_fmu) as z:
        names = z.namelist()
        assert "resources/vehicle.toml" in names and "resources/cycle.csv" in names
        assert "binaries/linux64/HevsimPlant.so" in names
        assert "Table 3" in z.read("resources/vehicle.toml").decode()  # the file's own text


def test_plant_fmu_with_fmpy_matches_native_run(plant_fmu, short_cycle, hev):
    native = hevsim.simulate(hev, short_cycle, CONFIG, controller=PythonRule())
    session = PlantSession(plant_fmu)
    ctrl = PythonRule()
    ctrl.reset(hev, short_cycle)
    h = 0.008
    try:
        for i in range(round(60.0 / h)):
            s = session.sensors()
            assert s.time_s == pytest.approx(i * h, abs=1e-9)
            session.set(ctrl.step(s))
            session.fmu.doStep(i * h, h)
        fuel, distance, speed, soc, t = session.get(
            "fuel_mass_kg", "distance_m", "vehicle_speed_m_s", "soc", "time_s"
        )
    finally:
        session.close()
    assert t == pytest.approx(60.0)
    # identical, not close: same pauses, same compiled code, doubles across FMI
    assert fuel == native.summary["fuel_kg"]
    assert distance / 1000.0 == native.summary["distance_km"]
    assert soc == native.summary["soc_final"]
    assert speed == native.data["vehicle_speed_m_s"][-1]
    assert native.summary["distance_km"] > 0.3 and native.summary["fuel_kg"] > 0.0


def test_plant_fmu_refuses_bad_steps_and_commands(plant_fmu):
    session = PlantSession(plant_fmu)
    try:
        session.set({"engine_torque_n_m": 30.0, "ratio": 0.0, "brake_torque_n_m": 0.0})
        with pytest.raises(FMICallException, match="discard"):
            session.fmu.doStep(0.0, 0.0025)  # not a whole number of 1 ms intervals
        assert (
            "not a whole multiple of the plant's communication interval 0.001 s"
            in (session.messages[-1])
        )
        session.fmu.doStep(0.0, 0.003)  # any whole multiple is accepted
        assert session.get("time_s")[0] == pytest.approx(0.003)
        with pytest.raises(FMICallException):
            session.fmu.doStep(1.0, 0.008)  # not the plant's time
        assert "master's time 1.000000 s is not the plant's 0.003000 s" in session.messages[-1]
        session.set({"ratio": float("nan")})
        with pytest.raises(FMICallException):
            session.fmu.doStep(0.003, 0.008)
        assert "'inputs of FMU plant' at t = 0.003 s: ratio = nan" in session.messages[-1]
        session.set({"ratio": 0.0})
        with pytest.raises(FMICallException):
            session.fmu.doStep(0.003, 61.0)
        assert "past the end of short60 at 60.000 s" in session.messages[-1]
    finally:
        session.close()


def test_plant_stepper_directly(short_cycle):
    plant = PlantStepper("baseline", short_cycle, CONFIG)
    assert plant.time_s == 0.0 and plant.end_time_s == pytest.approx(60.0)
    assert math.isnan(plant.outputs()["soc"])  # no battery
    with pytest.raises(ConfigurationError, match="not a whole multiple"):
        plant.advance({"engine_torque_n_m": 0.0, "ratio": 0.0, "brake_torque_n_m": 0.0}, 0.0)
    with pytest.raises(ControllerError, match="missing command 'ratio'"):
        plant.advance({"engine_torque_n_m": 0.0, "brake_torque_n_m": 0.0}, 0.008)
    s = plant.advance({"engine_torque_n_m": 20.0, "ratio": 0.0, "brake_torque_n_m": 0.0}, 0.5)
    assert s.time_s == pytest.approx(0.5) and s.vehicle_speed_m_s == 0.0
    assert s.engine_speed_rad_s > 50.0  # idling on the ECU's idle control


def test_export_embeds_a_changed_vehicle_and_refuses_bad_settings(tmp_path, hev, short_cycle):
    heavier = hev.with_updates({"body": {"test_mass_kg": 2500.0}})
    text = vehicle_to_toml(heavier)
    (tmp_path / "v.toml").write_text(text)
    assert hevsim.load_vehicle(tmp_path / "v.toml") == heavier
    path = export_plant_fmu(tmp_path / "heavy.fmu", heavier, "udds", period_s=0.016)
    md = read_model_description(str(path))
    assert float(md.defaultExperiment.stepSize) == pytest.approx(0.016)
    with zipfile.ZipFile(path) as z:
        assert "test_mass_kg = 2500.0" in z.read("resources/vehicle.toml").decode()
        assert "resources/cycle.csv" not in z.namelist()  # a built-in goes by name
    with pytest.raises(ConfigurationError, match="period_s = 0.0025 s is not a whole multiple"):
        export_plant_fmu(tmp_path / "x.fmu", "hev", short_cycle, period_s=0.0025)
    with pytest.raises(ConfigurationError, match="must end in .fmu"):
        export_plant_fmu(tmp_path / "x.zip", "hev", short_cycle)
    with pytest.raises(hevsim.errors.VehicleFileError, match="neither a built-in vehicle"):
        export_plant_fmu(tmp_path / "x.fmu", "no_such_car", short_cycle)
    assert not (tmp_path / "x.fmu").exists()


# ------------------------------------------------------------------------------------------
# the command line


def test_cli_export(tmp_path):
    out = tmp_path / "sub" / "hev_plant.fmu"
    result = CliRunner().invoke(
        fmu_app, ["export", "--vehicle", "hev", "--cycle", "ftp75", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "hev_plant.fmu" in result.output
    md = read_model_description(str(out), validate=True)
    assert float(md.defaultExperiment.stopTime) == pytest.approx(1874.0)
    with zipfile.ZipFile(out) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    assert root.find("UnitDefinitions") is not None


def test_cli_export_embeds_the_ambient_and_a_cold_start(tmp_path):
    out = tmp_path / "cold.fmu"
    args = ["export", "--cycle", "udds", "--out", str(out), "--ambient-temperature", "-7"]
    result = CliRunner().invoke(fmu_app, [*args, "--initial-temperature", "-7"])
    assert result.exit_code == 0, result.output
    md = read_model_description(str(out), validate=True)
    shown = {v.name: v.causality for v in md.modelVariables}
    for name in ("ambient_temperature_c", "ambient_pressure_kpa", "initial_temperature_c"):
        assert shown[name] == "calculatedParameter"  # the embedded conditions, for the importer
    with zipfile.ZipFile(out) as z:
        meta = json.loads(z.read(f"resources/{PLANT_META_FILE}"))
    assert meta["config"]["ambient"]["temperature_c"] == -7.0
    assert meta["config"]["initial_temperature_c"] == -7.0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--vehicle", "nope"], "neither a built-in vehicle"),
        (["--cycle", "nope.csv"], "no such file"),
        (["--period", "0.0005"], "not a whole multiple"),
        (["--dt", "-1"], "--dt (communication_interval_s): Input should be greater than 0"),
        (["--ambient-temperature", "-70"], "--ambient-temperature (ambient.temperature_c)"),
        (["--initial-temperature", "99"], "--initial-temperature (initial_temperature_c)"),
    ],
)
def test_cli_export_errors(tmp_path, args, message):
    result = CliRunner().invoke(fmu_app, ["export", "--out", str(tmp_path / "p.fmu"), *args])
    assert result.exit_code == 2
    assert message in result.output.replace("\n", " ")
    assert not (tmp_path / "p.fmu").exists()


# ------------------------------------------------------------------------------------------
# import: a controller FMU built with pythonfmu


def controller_source(
    class_name: str,
    inputs: list[str],
    outputs: list[str],
    *,
    step_size: float | None = 0.016,
    fail_at_s: float | None = None,
) -> str:
    register_in = "\n".join(
        f"        self.register_variable(Real({n!r}, causality=Fmi2Causality.input))"
        for n in inputs
    )
    register_out = "\n".join(
        f"        self.register_variable(Real({n!r}, causality=Fmi2Causality.output))"
        for n in outputs
    )
    init = "\n".join(f"        self.{n} = 0.0" for n in (*inputs, *outputs))
    experiment = "" if step_size is None else f"DefaultExperiment(step_size={step_size})"
    return textwrap.dedent(
        f'''
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status
{RULE}

class {class_name}(Fmi2Slave):
    """The rule of tests/test_fmi.py as a controller FMU."""

    default_experiment = {experiment or None}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k_rad_per_m = 1.0
{init}
        self.register_variable(Real("k_rad_per_m", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
{register_in}
{register_out}

    def do_step(self, t, h):
        if t >= {1e300 if fail_at_s is None else fail_at_s!r}:
            # pythonfmu 0.7 must not raise out of do_step (its C++ error path corrupts the
            # interpreter, docs/cosim.md): log and return False, the FMI way
            self.log("controller broke", Fmi2Status.error)
            return False
        self.engine_torque_n_m, self.ratio, self.brake_torque_n_m, isa = rule(
            self.k_rad_per_m, self.accelerator_pedal, self.vehicle_speed_m_s,
            self.engine_full_load_n_m, self.brake_torque_demand_n_m, self.isa_torque_min_n_m)
        if hasattr(self, "isa_torque_n_m"):
            self.isa_torque_n_m = isa
        return True
'''
    )


RULE_INPUTS = [
    "accelerator_pedal",
    "vehicle_speed_m_s",
    "engine_full_load_n_m",
    "brake_torque_demand_n_m",
    "isa_torque_min_n_m",
    "ratio_measured",
]
RULE_OUTPUTS = ["engine_torque_n_m", "ratio", "brake_torque_n_m", "isa_torque_n_m"]


def build_controller_fmu(folder: Path, class_name: str, source: str) -> Path:
    """Build a controller FMU with pythonfmu; leave nothing behind in sys.path/sys.modules
    (each test uses its own module name: pythonfmu loads slaves by module name)."""
    from pythonfmu import FmuBuilder

    module = class_name.lower()
    script = folder / f"{module}.py"
    script.write_text(source)
    path_before = list(sys.path)
    try:
        return FmuBuilder.build_FMU(script, dest=folder / f"{module}.fmu")
    finally:
        sys.path[:] = path_before
        sys.modules.pop(module, None)


def test_fmu_controller_matches_python_rule(tmp_path, short_cycle, hev):
    path = build_controller_fmu(
        tmp_path, "RuleCtrl", controller_source("RuleCtrl", RULE_INPUTS, RULE_OUTPUTS)
    )
    k = hev.ivt.final_drive_ratio / hev.body.wheel_radius_m
    ctrl = FMUController(path, start_values={"k_rad_per_m": k})
    assert ctrl.period_s == pytest.approx(0.016)  # from the FMU's DefaultExperiment
    assert ctrl.name == "FMU rulectrl.fmu"
    assert "ratio" in ctrl.inputs and "isa_torque_n_m" in ctrl.outputs
    with ctrl:
        via_fmu = hevsim.simulate(hev, short_cycle, CONFIG, controller=ctrl)
        again = hevsim.simulate(hev, short_cycle, CONFIG, controller=ctrl)  # a fresh instance
    native = hevsim.simulate(hev, short_cycle, CONFIG, controller=PythonRule(period_s=0.016))
    for key in ("fuel_kg", "distance_km", "soc_final"):
        assert via_fmu.summary[key] == native.summary[key], key
        assert again.summary[key] == native.summary[key], key
    for name in ("vehicle_speed_m_s", "engine_speed_rad_s", "ratio", "isa_torque_n_m"):
        np.testing.assert_array_equal(via_fmu.data[name], native.data[name], err_msg=name)
    assert via_fmu.summary["distance_km"] > 0.3


def test_fmu_controller_errors(tmp_path, short_cycle):
    with pytest.raises(FMUError, match="no such file"):
        FMUController(tmp_path / "missing.fmu")
    (tmp_path / "junk.fmu").write_text("not a zip")
    with pytest.raises(FMUError, match="'junk.fmu' cannot be read"):
        FMUController(tmp_path / "junk.fmu")
    no_ratio = build_controller_fmu(
        tmp_path,
        "NoRatio",
        controller_source("NoRatio", RULE_INPUTS, ["engine_torque_n_m", "brake_torque_n_m"]),
    )
    with pytest.raises(FMUError, match="'noratio.fmu' has no output 'ratio'"):
        FMUController(no_ratio)
    odd_input = build_controller_fmu(
        tmp_path,
        "OddInput",
        controller_source("OddInput", [*RULE_INPUTS, "warp_factor"], RULE_OUTPUTS),
    )
    with pytest.raises(FMUError, match="input 'warp_factor' is not a hevsim sensor"):
        FMUController(odd_input)
    good = build_controller_fmu(
        tmp_path,
        "Breaks",
        controller_source("Breaks", RULE_INPUTS, RULE_OUTPUTS, step_size=None, fail_at_s=2.0),
    )
    with pytest.raises(FMUError, match="no parameter 'gain'"):
        FMUController(good, start_values={"gain": 1.0})
    ctrl = FMUController(good)
    assert ctrl.period_s == 0.008  # no DefaultExperiment step: the paper's SCU period
    with pytest.raises(FMUError, match="step\\(\\) before reset\\(\\)"):
        ctrl.step(None)
    with pytest.raises(
        ControllerError,
        match=r"controller FMU 'breaks.fmu': fmi2DoStep at t = 2\.000 s failed.*controller broke",
    ):
        hevsim.simulate("hev", short_cycle, CONFIG, controller=ctrl)
    ctrl.close()
    ctrl.period_s = 0.0125
    with pytest.raises(ControllerError, match="not a whole multiple"):
        hevsim.simulate("hev", short_cycle, CONFIG, controller=ctrl)


def test_exported_fmu_passes_fmpy_validation(plant_fmu):
    """Issue 11, item 16: ModelStructure/InitialUnknowns lists every output and calculated
    parameter, so fmpy.validation.validate_fmu finds nothing."""
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(plant_fmu)) == []


# ------------------------------------------------------------------------------------------
# pythonfmu's binary and the host's heap


def _missing_references(module_name: str) -> int:
    """How many references the module's globals lack: its module and every function defined
    in it own one each; a count below theirs frees the dict while they still use it."""
    import gc
    import types

    gc.collect()
    namespace = sys.modules[module_name].__dict__
    owned_by = types.FunctionType | types.ModuleType
    owners = [r for r in gc.get_referrers(namespace) if isinstance(r, owned_by)]
    return max(0, len(owners) - (sys.getrefcount(namespace) - 1))


def test_instantiating_pythonfmu_fmus_leaves_their_modules_globals_owned(
    tmp_path, plant_fmu, short_cycle, hev
):
    """pythonfmu 0.6.4-0.7.0's binary releases a reference to the slave module's globals at
    every instantiation that it never took; with nothing given back, a few instantiations free
    the dict under its module and glibc aborts the process at exit (a docs build did). Both
    FMU paths give it back: FMUController after each instantiation, the plant's slave in its
    constructor."""
    from hevsim.cosim.fmi import pythonfmu_overreleases

    md = read_model_description(str(plant_fmu))
    assert pythonfmu_overreleases(md.generationTool)  # the pythonfmu these tests run with
    for _ in range(4):
        PlantSession(plant_fmu).close()
    assert _missing_references("hevsim_plant_slave") == 0

    path = build_controller_fmu(
        tmp_path, "HeapCtrl", controller_source("HeapCtrl", RULE_INPUTS, RULE_OUTPUTS)
    )
    k = hev.ivt.final_drive_ratio / hev.body.wheel_radius_m
    with FMUController(path, start_values={"k_rad_per_m": k}) as ctrl:
        for _ in range(4):
            ctrl.reset(hev, short_cycle)
        assert _missing_references("heapctrl") == 0


@pytest.mark.parametrize(
    ("tool", "expected"),
    [
        ("PythonFMU 0.7.0", True),
        ("PythonFMU 0.6.4", True),
        ("PythonFMU 0.6.3", False),
        ("pythonfmu 1.2.0rc1", True),
        ("Dymola 2024x", False),
        (None, False),
    ],
)
def test_which_pythonfmu_versions_are_balanced(tool, expected):
    from hevsim.cosim.fmi import pythonfmu_overreleases

    assert pythonfmu_overreleases(tool) is expected
