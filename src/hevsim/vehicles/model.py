"""A vehicle file (TOML) and its validation.

A vehicle file has one table per component (``[engine]``, ``[ivt]``, ``[body]``,
``[accessory]``, ``[driver]``, ``[supervisor]``, ``[rates]``, and for a hybrid ``[isa]`` and
``[battery]``), with unit-suffixed keys. Every key the paper does not give carries its reason
and source in a comment beside it. Unknown keys, wrong types (no coercion: ``true`` or
``"2200"`` for a number is refused, an int for a float is accepted), missing and out-of-range
values are refused with the file, the key path and the allowed range.

Required tables
---------------
A *file* must hold ``name`` and the tables of its powertrain (:func:`required_tables`):
``[engine]``, ``[ivt]``, ``[body]``, ``[accessory]`` and ``[supervisor]``, and for a hybrid
(a file with ``[isa]`` or ``[battery]``, or a hybrid ``supervisor.strategy``) also ``[isa]``
and ``[battery]``. Two tables may be left out, and then take the paper's values:
``[driver]`` (the PID gains of Table 6) and ``[rates]`` (the controller periods of §4.2);
both are settings of the test rather than of the vehicle. A file holding only
``name = "x"`` is refused, naming the missing tables, instead of running as the default
baseline. Keys left out *inside* a table take the documented defaults of its component.

The Python API (``VehicleConfig(name=...)``, :meth:`VehicleConfig.with_updates`) keeps the
defaults: code states what it builds, in view of the class's signature, and ``with_updates``
always starts from a complete vehicle. Only files are checked for their tables.

Mass
----
The test mass is derived from the components (NREL FASTSim's ``Mass`` trait):
``body.glider_mass_kg + engine.mass_kg + ivt.mass_kg (+ isa.mass_kg + battery.mass_kg)``,
unless ``body.test_mass_kg`` is given, which overrides it; the derived value is reported
beside the override (:attr:`VehicleConfig.mass_report`). Read the mass of a run from
:attr:`VehicleConfig.test_mass_kg`. The shipped files give Table 3's GVWR as the override
(2200 kg, 2220 kg); their derived masses are 2200 kg and 2219.96 kg.
"""

from __future__ import annotations

import math
import re
import sys
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from ..components.battery import BatteryParams
from ..components.body import BodyParams
from ..components.cabin import CabinParams
from ..components.cell_pack import CellPackParams
from ..components.engine import EngineParams
from ..components.engine_thermal import EngineThermalParams
from ..components.gearbox import GearboxParams
from ..components.isa import IsaParams
from ..components.ivt import IvtParams
from ..components.k0_clutch import K0ClutchParams
from ..components.launch_clutch import LaunchClutchParams
from ..components.planetary import PlanetaryParams
from ..components.reduction import ReductionParams
from ..components.torque_converter import TorqueConverterParams
from ..controllers.driver import DriverParams
from ..controllers.ev_supervisor import EvSupervisorParams
from ..controllers.series_supervisor import SeriesSupervisorParams
from ..controllers.shift_schedule import ShiftScheduleParams
from ..controllers.split_supervisor import PowerSplitSupervisorParams
from ..controllers.supervisor import (
    HYBRID_ONLY_FIELDS,
    STRATEGY_FIELDS,
    ControllerRates,
    SupervisorParams,
)
from ..errors import VehicleFileError
from ..params import Params
from .targets import PerformanceTargets

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


#: Fields that by design change no result of a run, with the reason. Every other field of a
#: vehicle must change a run's fuel, SOC, distance or speed error (tests/test_every_key.py).
REPORT_ONLY: dict[str, str] = {
    "name": "the vehicle's label in reports, tables and file names",
    "description": "free text shown in reports",
}


#: Engine fields that act only in the stratified-charge region (a homogeneous engine, with
#: ``stratified_max_speed_rpm`` or ``stratified_max_bmep_bar`` zero, does not read them).
STRATIFIED_ONLY_ENGINE_FIELDS = (
    "stratified_max_speed_rpm",
    "stratified_max_bmep_bar",
    "indicated_efficiency_ref_stratified",
    "light_load_loss_stratified",
    "light_load_imep_stratified_bar",
    "stratified_manifold_pressure_bar",
)


def report_only_fields(vehicle: VehicleConfig) -> dict[str, str]:
    """:data:`REPORT_ONLY`, plus the component masses when ``body.test_mass_kg`` overrides
    them (they are then reported as the derived mass and change nothing else)."""
    out = dict(REPORT_ONLY)
    if vehicle.targets is not None:
        for name in PerformanceTargets.model_fields:
            out[f"targets.{name}"] = "a performance target: compared with hevsim perf, runs nothing"
    engine = vehicle.engine
    if vehicle.architecture.has_engine and (
        engine.stratified_max_speed_rpm == 0.0 or engine.stratified_max_bmep_bar == 0.0
    ):
        for key in STRATIFIED_ONLY_ENGINE_FIELDS:
            out[f"engine.{key}"] = "the engine has no stratified region (a limit is zero)"
    if vehicle.architecture.has_engine and not vehicle.architecture.has_battery:
        out["engine_thermal.idle_stop_min_temperature_c"] = (
            "a conventional car has no idle stop to hold off"
        )
    if vehicle.architecture_name == "series":
        out["traction_battery.charger_efficiency"] = (
            "a series hybrid is never charged from the wall (the BEV's wall energy only)"
        )
    if vehicle.body.test_mass_kg is not None:
        for path in vehicle.mass_breakdown_kg:
            out[path] = (
                "overridden by body.test_mass_kg: reported as the derived mass beside it only"
            )
    return out


class AccessoryParams(Params):
    """Accessory load (paper Table 3): 1 kW mechanical on the engine, or electrical on the
    battery in the hybrid."""

    power_w: float = Field(1000.0, ge=0.0, le=20000.0, description="[W] Table 3")
    kind: Literal["mechanical", "electrical"] = "mechanical"
    dc_dc_efficiency: float = Field(
        1.0,
        ge=0.5,
        le=1.0,
        description="[-] an electrical accessory draws power_w through a DC/DC converter of "
        "this efficiency (the battery gives power_w / efficiency); a mechanical one has none",
    )

    @model_validator(mode="after")
    def _converter_only_when_electrical(self) -> AccessoryParams:
        if self.kind == "mechanical" and self.dc_dc_efficiency != 1.0:
            raise ValueError(
                "accessory.dc_dc_efficiency applies to an electrical accessory only; a "
                f"mechanical one (on the engine) has no converter, got {self.dc_dc_efficiency}"
            )
        return self

    @property
    def battery_power_w(self) -> float:
        """Power the electrical accessory draws at the battery terminals [W]."""
        return self.power_w / self.dc_dc_efficiency


class PowertrainParams(Params):
    """Which architecture assembles the components (``hevsim vehicles`` lists them)."""

    architecture: str = Field(..., description="a name of hevsim.architectures.ARCHITECTURES")

    @field_validator("architecture")
    @classmethod
    def _known(cls, name: str) -> str:
        from ..architectures import ARCHITECTURES

        if name not in ARCHITECTURES:
            raise ValueError(f"unknown architecture {name!r}; known: {', '.join(ARCHITECTURES)}")
        return name


#: tables every architecture reads (beside its own required ones)
COMMON_TABLES = ("name", "description", "powertrain", "driver", "rates", "targets", "cabin")


class VehicleConfig(Params):
    """A whole vehicle: its architecture, components, controllers and their rates."""

    name: str = Field(..., min_length=1, max_length=80)
    description: str = ""
    powertrain: PowertrainParams | None = None
    engine: EngineParams = EngineParams()
    # the engine's warm-up (every architecture with an engine; defaults when absent)
    engine_thermal: EngineThermalParams = EngineThermalParams()
    ivt: IvtParams = IvtParams()
    body: BodyParams = BodyParams()
    accessory: AccessoryParams = AccessoryParams()
    driver: DriverParams = DriverParams()
    supervisor: SupervisorParams = SupervisorParams()
    rates: ControllerRates = ControllerRates()
    isa: IsaParams | None = None
    battery: BatteryParams | None = None
    # battery-electric (architecture "bev")
    motor: IsaParams | None = None
    reduction: ReductionParams | None = None
    traction_battery: CellPackParams | None = None
    ev_supervisor: EvSupervisorParams | None = None
    # what hevsim perf compares with (report-only)
    targets: PerformanceTargets | None = None
    # cabin climate control against the ambient (off by default)
    cabin: CabinParams = CabinParams()
    # stepped automatic (architecture "conventional_at")
    torque_converter: TorqueConverterParams | None = None
    gearbox: GearboxParams | None = None
    shift_schedule: ShiftScheduleParams | None = None
    # dual-clutch or automated manual gearbox (conventional_at, gearbox.kind "dct" / "amt")
    launch_clutch: LaunchClutchParams | None = None
    # power-split hybrid (architecture "power_split")
    planetary: PlanetaryParams | None = None
    mg1: IsaParams | None = None
    mg2: IsaParams | None = None
    split_supervisor: PowerSplitSupervisorParams | None = None
    # P2 hybrid (architecture "p2_at"): the disconnect clutch; the machine is [isa]
    k0_clutch: K0ClutchParams | None = None
    # series hybrid (architecture "series"): also [engine], [motor], [reduction],
    # [traction_battery]
    generator: IsaParams | None = None
    series_supervisor: SeriesSupervisorParams | None = None

    @model_validator(mode="before")
    @classmethod
    def _tables_of_the_architecture(cls, data: Any) -> Any:
        """A file that names its architecture holds only the tables that architecture reads."""
        if not isinstance(data, dict) or not isinstance(data.get("powertrain"), dict):
            return data
        from ..architectures import ARCHITECTURES

        arch = ARCHITECTURES.get(data["powertrain"].get("architecture"))
        if arch is None:
            return data
        used = set(COMMON_TABLES) | set(arch.required_tables) | set(arch.optional_tables)
        unused = sorted(
            key
            for key, value in data.items()
            if key not in used and key in cls.model_fields and value is not None
        )
        if unused:
            raise ValueError(
                f"architecture {arch.name!r} does not use the table(s) "
                f"{', '.join('[' + k + ']' for k in unused)}; remove them"
            )
        return data

    @model_validator(mode="after")
    def _cabin_heater(self) -> VehicleConfig:
        if self.cabin.heater == "coolant" and not self.architecture.has_engine:
            raise ValueError(
                "cabin.heater = 'coolant' needs an engine's heater core; architecture "
                f"{self.architecture_name!r} has none: use 'electric'"
            )
        return self

    @model_validator(mode="after")
    def _stratified_margin_needs_a_stratified_engine(self) -> VehicleConfig:
        margin = self.supervisor.stratified_torque_margin
        engine = self.engine
        has_mode = (
            engine is not None
            and engine.stratified_max_speed_rpm > 0.0
            and engine.stratified_max_bmep_bar > 0.0
        )
        if margin != 0.0 and not has_mode:
            raise ValueError(
                f"supervisor.stratified_torque_margin = {margin!r} needs an engine with a "
                "stratified charge (engine.stratified_max_speed_rpm and "
                "engine.stratified_max_bmep_bar above 0); remove it or leave it at 0"
            )
        return self

    @model_validator(mode="after")
    def _hybrid_is_complete(self) -> VehicleConfig:
        for path in self.architecture.unused_fields:
            table, key = path.split(".")
            default = type(getattr(self, table)).model_fields[key].default
            if getattr(getattr(self, table), key) != default:
                raise ValueError(
                    f"{path} is not used by architecture {self.architecture_name!r}; remove it "
                    "or leave it at its default"
                )
        if self.supervisor.gear_choice != "schedule" and self.architecture_name != "p2_at":
            raise ValueError(
                f"supervisor.gear_choice = {self.supervisor.gear_choice!r}: only the P2 "
                "hybrid's ECMS chooses gears; leave it at 'schedule'"
            )
        if self.architecture_name == "bev":
            for table in ("motor", "reduction", "traction_battery", "ev_supervisor"):
                if getattr(self, table) is None:
                    raise ValueError(f"a battery-electric vehicle needs [{table}]")
            if self.accessory.kind != "electrical":
                raise ValueError("accessory.kind must be 'electrical' without an engine")
            return self
        if self.architecture_name == "series":
            self._series_is_complete()
            return self
        if self.architecture_name == "power_split":
            return self._power_split_is_complete()
        if self.architecture_name == "p2_at":
            if self.k0_clutch is None:
                raise ValueError("a P2 hybrid needs [k0_clutch]")
            if self.supervisor.strategy != "ecms":
                raise ValueError(
                    f"supervisor.strategy = {self.supervisor.strategy!r}: the P2 hybrid "
                    "runs 'ecms' only"
                )
            if self.gearbox is not None and self.gearbox.kind != "automatic":
                raise ValueError(
                    f"gearbox.kind = {self.gearbox.kind!r}: the P2 hybrid is built with a "
                    "torque-converter automatic only (a dual-clutch P2 is not built yet)"
                )
        if self.architecture_name in ("conventional_at", "p2_at"):
            for table in ("gearbox", "shift_schedule"):
                if getattr(self, table) is None:
                    raise ValueError(f"a stepped gearbox needs [{table}]")
            kind = self.gearbox.kind
            launch, other = (
                ("torque_converter", "launch_clutch")
                if kind == "automatic"
                else ("launch_clutch", "torque_converter")
            )
            if getattr(self, launch) is None:
                raise ValueError(f"gearbox.kind = {kind!r} needs [{launch}]")
            if getattr(self, other) is not None:
                raise ValueError(
                    f"gearbox.kind = {kind!r} is launched by its [{launch}], not a "
                    f"{other.replace('_', ' ')}: remove [{other}]"
                )
            if kind != "automatic":
                lockup = ("lockup_min_gear", "lockup_min_speed_km_h", "lockup_max_pedal")
                defaults = ShiftScheduleParams.model_fields
                changed = [
                    f for f in lockup if getattr(self.shift_schedule, f) != defaults[f].default
                ]
                if changed:
                    raise ValueError(
                        f"shift_schedule.{changed[0]} is the converter lock-up's schedule; "
                        f"gearbox.kind = {kind!r} has none (its launch clutch closes by itself): "
                        "remove it"
                    )
            n_lines = len(self.shift_schedule.upshift_light_km_h)
            if n_lines != self.gearbox.n_gears - 1:
                raise ValueError(
                    f"shift_schedule has {n_lines} shift lines for {self.gearbox.n_gears} gears; "
                    f"give {self.gearbox.n_gears - 1} (1-2, 2-3, ...)"
                )
            if self.shift_schedule.lockup_min_gear > self.gearbox.n_gears:
                raise ValueError(
                    f"shift_schedule.lockup_min_gear ({self.shift_schedule.lockup_min_gear}) "
                    f"exceeds the {self.gearbox.n_gears} gears"
                )
        hybrid = self.isa is not None or self.battery is not None
        if hybrid and (self.isa is None or self.battery is None):
            missing = "isa" if self.isa is None else "battery"
            raise ValueError(f"a hybrid needs both [isa] and [battery]; [{missing}] is missing")
        if hybrid and self.supervisor.strategy == "baseline":
            raise ValueError(
                "supervisor.strategy = 'baseline' cannot drive an ISA; use 'ecms' or 'rule_based'"
            )
        if not hybrid and self.supervisor.strategy != "baseline":
            raise ValueError(
                f"supervisor.strategy = {self.supervisor.strategy!r} needs [isa] and [battery]"
            )
        if hybrid and self.accessory.kind != "electrical":
            raise ValueError("accessory.kind must be 'electrical' on a hybrid (paper Table 3)")
        if not hybrid and self.accessory.kind != "mechanical":
            raise ValueError("accessory.kind must be 'mechanical' without a battery")
        sup = self.supervisor
        unused = [] if hybrid else list(HYBRID_ONLY_FIELDS)
        unused += [f for k, fields in STRATEGY_FIELDS.items() if k != sup.strategy for f in fields]
        defaults = SupervisorParams.model_fields
        changed = [f for f in unused if getattr(sup, f) != defaults[f].default]
        if changed:
            shown = ", ".join(f"supervisor.{f} = {getattr(sup, f)!r}" for f in changed)
            raise ValueError(
                f"{shown}: not used by supervisor.strategy = {sup.strategy!r}"
                + ("" if hybrid else " (no [isa] and [battery])")
                + "; remove the key(s) or leave them at their defaults"
            )
        if self.battery is not None:
            bat = self.battery
            if not bat.soc_min <= self.supervisor.soc_target <= bat.soc_max:
                raise ValueError(
                    f"supervisor.soc_target ({self.supervisor.soc_target}) must lie within "
                    f"[battery.soc_min, battery.soc_max] = [{bat.soc_min}, {bat.soc_max}]"
                )
        return self

    def _power_split_is_complete(self) -> VehicleConfig:
        for table in ("planetary", "mg1", "mg2", "battery", "split_supervisor"):
            if getattr(self, table) is None:
                raise ValueError(f"a power-split hybrid needs [{table}]")
        if self.accessory.kind != "electrical":
            raise ValueError("accessory.kind must be 'electrical' on a power-split hybrid")
        bat, sup = self.battery, self.split_supervisor
        if not bat.soc_min <= sup.soc_target <= bat.soc_max:
            raise ValueError(
                f"split_supervisor.soc_target ({sup.soc_target}) must lie within "
                f"[battery.soc_min, battery.soc_max] = [{bat.soc_min}, {bat.soc_max}]"
            )
        return self

    def _series_is_complete(self) -> None:
        tables = ("generator", "motor", "reduction", "traction_battery", "series_supervisor")
        for table in tables:
            if getattr(self, table) is None:
                raise ValueError(f"a series hybrid needs [{table}]")
        if self.accessory.kind != "electrical":
            raise ValueError("accessory.kind must be 'electrical' on a series hybrid")
        sup = self.series_supervisor
        bat = self.traction_battery
        if not (bat.soc_min < sup.soc_low and sup.soc_max_force_off < bat.soc_max):
            raise ValueError(
                f"series_supervisor.soc_low ({sup.soc_low}) .. soc_max_force_off "
                f"({sup.soc_max_force_off}) must lie within (traction_battery.soc_min, "
                f"traction_battery.soc_max) = ({bat.soc_min}, {bat.soc_max})"
            )
        if not self.engine.idle_speed_rpm < sup.genset_min_speed_rpm:
            raise ValueError(
                f"engine.idle_speed_rpm ({self.engine.idle_speed_rpm}), where the cranked engine "
                f"is fuelled, must be below series_supervisor.genset_min_speed_rpm "
                f"({sup.genset_min_speed_rpm})"
            )
        top_rpm = min(self.engine.max_speed_rpm, self.generator.max_speed_rpm)
        if sup.genset_max_speed_rpm > top_rpm:
            raise ValueError(
                f"series_supervisor.genset_max_speed_rpm ({sup.genset_max_speed_rpm}) exceeds "
                f"the engine's or the generator's max_speed_rpm ({top_rpm})"
            )

    @property
    def derived_test_mass_kg(self) -> float:
        """Test mass from the components [kg]: glider + engine + IVT (+ ISA + battery)."""
        return math.fsum(self.mass_breakdown_kg.values())

    @property
    def mass_breakdown_kg(self) -> dict[str, float]:
        """Mass of each part counted in :attr:`derived_test_mass_kg` [kg], by key path."""
        if self.architecture_name == "bev":
            return {
                "body.glider_mass_kg": self.body.glider_mass_kg,
                "motor.mass_kg": self.motor.mass_kg,
                "traction_battery.mass_kg": self.traction_battery.mass_kg,
            }
        if self.architecture_name == "series":
            return {
                "body.glider_mass_kg": self.body.glider_mass_kg,
                "engine.mass_kg": self.engine.mass_kg,
                "generator.mass_kg": self.generator.mass_kg,
                "motor.mass_kg": self.motor.mass_kg,
                "traction_battery.mass_kg": self.traction_battery.mass_kg,
            }
        if self.architecture_name == "power_split":
            return {
                "body.glider_mass_kg": self.body.glider_mass_kg,
                "engine.mass_kg": self.engine.mass_kg,
                "planetary.mass_kg": self.planetary.mass_kg,
                "mg1.mass_kg": self.mg1.mass_kg,
                "mg2.mass_kg": self.mg2.mass_kg,
                "battery.mass_kg": self.battery.mass_kg,
            }
        if self.architecture_name in ("conventional_at", "p2_at"):
            launch = "torque_converter" if self.gearbox.is_automatic else "launch_clutch"
            parts = {
                "body.glider_mass_kg": self.body.glider_mass_kg,
                "engine.mass_kg": self.engine.mass_kg,
                f"{launch}.mass_kg": getattr(self, launch).mass_kg,
                "gearbox.mass_kg": self.gearbox.mass_kg,
            }
            if self.k0_clutch is not None:
                parts["k0_clutch.mass_kg"] = self.k0_clutch.mass_kg
                parts["isa.mass_kg"] = self.isa.mass_kg
                parts["battery.mass_kg"] = self.battery.mass_kg
            return parts
        parts = {
            "body.glider_mass_kg": self.body.glider_mass_kg,
            "engine.mass_kg": self.engine.mass_kg,
            "ivt.mass_kg": self.ivt.mass_kg,
        }
        if self.isa is not None:
            parts["isa.mass_kg"] = self.isa.mass_kg
        if self.battery is not None:
            parts["battery.mass_kg"] = self.battery.mass_kg
        return parts

    @property
    def test_mass_kg(self) -> float:
        """The vehicle's test mass [kg]: ``body.test_mass_kg`` when given (an override),
        otherwise :attr:`derived_test_mass_kg`. This is the mass a run uses."""
        override = self.body.test_mass_kg
        return float(override) if override is not None else self.derived_test_mass_kg

    @property
    def mass_report(self) -> str:
        """One line: the test mass, whether it is overridden, and the derived value beside it."""
        derived = self.derived_test_mass_kg
        if self.body.test_mass_kg is None:
            return f"{derived:.2f} kg, derived from the components"
        diff = self.body.test_mass_kg - derived
        return (
            f"{self.body.test_mass_kg:.2f} kg (body.test_mass_kg override); derived from the "
            f"components {derived:.2f} kg ({diff:+.2f} kg)"
        )

    @property
    def is_hybrid(self) -> bool:
        """True when the vehicle has an engine and a battery (a hybrid electric vehicle)."""
        arch = self.architecture
        return arch.has_engine and arch.has_battery

    @property
    def architecture_name(self) -> str:
        """The ``[powertrain] architecture``; without the table, the paper's two by their
        components (ISA and battery: ``p1_ivt``; neither: ``conventional_ivt``)."""
        if self.powertrain is not None:
            return self.powertrain.architecture
        return "p1_ivt" if self.isa is not None else "conventional_ivt"

    @property
    def architecture(self):
        """The :class:`hevsim.architectures.Architecture` that assembles this vehicle."""
        from ..architectures import get_architecture

        return get_architecture(self.architecture_name)

    def model_dump(self, **kwargs) -> dict[str, Any]:
        """The vehicle as data, without the tables its architecture does not read (so that
        the data validate again as this vehicle)."""
        kwargs.setdefault("exclude", set(self.unused_tables))
        return super().model_dump(**kwargs)

    @property
    def unused_tables(self) -> tuple[str, ...]:
        """Component tables this vehicle's architecture does not read (they hold defaults)."""
        arch = self.architecture
        used = set(COMMON_TABLES) | set(arch.required_tables) | set(arch.optional_tables)
        return tuple(
            name
            for name, value in self
            if name not in used and (isinstance(value, Params) or value is None)
        )

    @property
    def initial_soc(self) -> float:
        """SOC at the start of a run [-] (NaN without a battery)."""
        pack = self.traction_battery or self.battery
        return pack.initial_soc if pack is not None else math.nan

    def with_updates(self, updates: dict[str, Any]) -> VehicleConfig:
        """A copy with ``{"battery.capacity_ah": 8.0, ...}`` applied and validated again."""
        data = self.model_dump()
        for path, value in updates.items():
            node = data
            keys = path.split(".")
            for key in keys[:-1]:
                if not isinstance(node, dict) or key not in node or node[key] is None:
                    raise VehicleFileError(f"{self.name}: no such key path {path!r}")
                node = node[key]
            if not isinstance(node, dict) or keys[-1] not in node:
                raise VehicleFileError(f"{self.name}: no such key path {path!r}")
            node[keys[-1]] = value
        return _validate(data, source=f"{self.name} (updated)")


def vehicle_names() -> list[str]:
    """Names of the vehicle files shipped with hevsim."""
    folder = resources.files("hevsim.vehicles")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


#: a TOML table header line, ``[body]`` (a trailing comment allowed)
TABLE_HEADER = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")


def table_span(lines: list[str], table: str) -> tuple[int | None, int]:
    """[first line after its header, the next header) of ``table`` in a vehicle file's lines;
    ``""`` is the top level. The start is None when the file has no such table."""
    start = 0 if table == "" else None
    for i, line in enumerate(lines):
        m = TABLE_HEADER.match(line)
        if m:
            if start is not None:
                return start, i
            if m.group(1).strip() == table:
                start = i + 1
    return start, len(lines)


def vehicle_text(name_or_path: str | Path) -> tuple[str, str]:
    """(where it came from, text) of a built-in vehicle file or a TOML path, as written."""
    text_name = str(name_or_path)
    if text_name in vehicle_names():
        source = f"{text_name}.toml (built in)"
        return source, resources.files("hevsim.vehicles").joinpath(f"{text_name}.toml").read_text(
            encoding="utf-8"
        )
    path = Path(text_name)
    if not path.is_file():
        raise VehicleFileError(
            f"{path}: no such vehicle file (built-in vehicles: {', '.join(vehicle_names())})"
        )
    return str(path), path.read_text(encoding="utf-8", errors="replace")


def load_vehicle(name_or_path: str | Path) -> VehicleConfig:
    """Load and validate a vehicle: a shipped name (``"baseline"``, ``"hev"``) or a TOML path.

    Raises
    ------
    VehicleFileError
        naming the file, the key path and what was expected.
    """
    if isinstance(name_or_path, VehicleConfig):
        return name_or_path
    text_name = str(name_or_path)
    path = Path(text_name)
    if text_name in vehicle_names():
        source = f"{text_name}.toml (built in)"
        text = resources.files("hevsim.vehicles").joinpath(f"{text_name}.toml").read_text()
    elif path.suffix.lower() == ".toml" or path.exists():
        if not path.is_file():
            raise VehicleFileError(
                f"{path}: no such vehicle file (built-in vehicles: {', '.join(vehicle_names())})"
            )
        source = str(path)
        text = _read_toml_text(path)
    else:
        raise VehicleFileError(
            f"{text_name!r} is neither a built-in vehicle ({', '.join(vehicle_names())}) "
            "nor a .toml file"
        )
    return vehicle_from_text(text, source)


def vehicle_from_text(text: str, source: str) -> VehicleConfig:
    """Validate the TOML text of a vehicle file; errors name ``source`` and the key path."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{source}: not valid TOML: {exc}") from None
    check_required_tables(data, required_tables(data), source)
    return _validate(data, source)


#: Tables (and top-level keys) every vehicle file must hold, whatever its powertrain.
BASE_TABLES = ("name", "engine", "ivt", "body", "accessory", "supervisor")
#: Tables a hybrid file must hold as well.
HYBRID_TABLES = ("isa", "battery")
#: Tables a file may leave out, with where their defaults come from.
OPTIONAL_TABLES = {
    "driver": "paper Table 6 PID gains",
    "rates": "paper §4.2 controller periods",
}


def required_tables(data: dict[str, Any]) -> list[str]:
    """The tables a vehicle file's powertrain needs (see the module docstring).

    A file names its architecture in ``[powertrain]``; that architecture lists the tables
    it needs. Without a known architecture, the paper's tables are asked for (a hybrid's when
    the file has ``[isa]`` or ``[battery]`` or names a hybrid ``supervisor.strategy``).
    """
    powertrain = data.get("powertrain")
    if isinstance(powertrain, dict):
        from ..architectures import ARCHITECTURES

        arch = ARCHITECTURES.get(powertrain.get("architecture"))
        if arch is not None:
            return ["name", "powertrain", *arch.required_tables]
    supervisor = data.get("supervisor")
    strategy = supervisor.get("strategy") if isinstance(supervisor, dict) else None
    hybrid = "isa" in data or "battery" in data or strategy in ("ecms", "rule_based")
    return ["powertrain", *BASE_TABLES] + (list(HYBRID_TABLES) if hybrid else [])


def check_required_tables(data: dict[str, Any], required: list[str], source: str) -> None:
    """Refuse a file that lacks any of ``required``, naming every missing table at once.

    Raises
    ------
    VehicleFileError
        ``"<source>: missing required table(s) [engine], [ivt], ..."``.
    """
    missing = [key for key in required if key not in data]
    if missing:
        shown = ", ".join(key if key == "name" else f"[{key}]" for key in missing)
        needed = ", ".join(key if key == "name" else f"[{key}]" for key in required)
        optional = " and ".join(f"[{k}] ({why})" for k, why in OPTIONAL_TABLES.items())
        raise VehicleFileError(
            f"{source}: missing required {shown}; a vehicle file must give {needed}; only "
            f"{optional} may be left out"
        )


def _read_toml_text(path: Path) -> str:
    """The text of a vehicle file: UTF-8, a leading byte-order mark dropped; other bytes are
    refused naming the file and the line."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise VehicleFileError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise VehicleFileError(
            f"{path}:{line}: expected UTF-8 text (TOML), got byte 0x{data[exc.start]:02x} that is "
            "not (a Latin-1 file? a binary file?); save it as UTF-8"
        ) from None


def _validate(data: dict[str, Any], source: str) -> VehicleConfig:
    try:
        return VehicleConfig.model_validate(data)
    except ValidationError as exc:
        lines = [f"{source}: {exc.error_count()} invalid value(s)"]
        for err in exc.errors():
            lines.append("  " + _describe(err))
        raise VehicleFileError("\n".join(lines)) from None


def _describe(err: dict[str, Any]) -> str:
    """One line: key path, what was wrong, the allowed range where there is one."""
    loc = [str(part) for part in err.get("loc", ())]
    # pydantic puts the union branch name into the path of optional tables: drop it
    loc = [part for part in loc if part not in ("function-after[_hybrid_is_complete()]",)]
    key = ".".join(loc) if loc else "(file)"
    kind = err.get("type", "")
    msg = err.get("msg", "")
    if kind == "extra_forbidden":
        allowed = _allowed_keys(loc)
        hint = f"; allowed keys: {', '.join(allowed)}" if allowed else ""
        return f"{key}: unknown key{hint}"
    if kind == "missing":
        return f"{key}: required value is missing"
    bounds = _bounds(loc)
    rng = f" (allowed range {bounds})" if bounds else ""
    got = err.get("input")
    shown = "" if isinstance(got, dict) else f", got {got!r}"
    return f"{key}: {msg}{shown}{rng}"


def _field_info(loc: list[str]):
    model: Any = VehicleConfig
    info = None
    for part in loc:
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return None
        info = fields[part]
        annotation = info.annotation
        args = getattr(annotation, "__args__", ())
        model = next((a for a in args if hasattr(a, "model_fields")), annotation)
    return info


def _allowed_keys(loc: list[str]) -> list[str]:
    model: Any = VehicleConfig
    for part in loc[:-1]:
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return []
        annotation = fields[part].annotation
        args = getattr(annotation, "__args__", ())
        model = next((a for a in args if hasattr(a, "model_fields")), annotation)
    fields = getattr(model, "model_fields", None)
    return sorted(fields) if fields else []


def _bounds(loc: list[str]) -> str:
    info = _field_info(loc)
    if info is None:
        return ""
    lo = hi = None
    lo_incl = hi_incl = True
    for meta in info.metadata:
        if getattr(meta, "ge", None) is not None:
            lo = meta.ge
        if getattr(meta, "gt", None) is not None:
            lo, lo_incl = meta.gt, False
        if getattr(meta, "le", None) is not None:
            hi = meta.le
        if getattr(meta, "lt", None) is not None:
            hi, hi_incl = meta.lt, False
    if lo is None and hi is None:
        return ""
    left = ("[" if lo_incl else "(") + (f"{lo:g}" if lo is not None else "-inf")
    right = (f"{hi:g}" if hi is not None else "inf") + ("]" if hi_incl else ")")
    return f"{left}, {right}"


def _finite(x: float) -> bool:
    return math.isfinite(x)
