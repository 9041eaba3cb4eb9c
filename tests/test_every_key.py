"""Every key does something, or is refused, or is report-only.

The walker visits every field of every parameter object reachable from a shipped
:class:`~hevsim.VehicleConfig` (``baseline`` and ``hev``), perturbs it within its allowed range
and runs a short cycle: fuel, final SOC, distance or speed error must change. A field whose
every other value is refused by validation (a key fixed by the powertrain) passes as refused.
Fields listed by :func:`hevsim.vehicles.model.report_only_fields` must change *nothing*.
A field that does nothing and is not report-only is a bug; the ones known today are marked
``xfail(strict=True)`` below, so the list stays visible and the mark must go once wired.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import typing
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel

from hevsim import VehicleConfig, load_vehicle
from hevsim.architectures import ivt_driveline, p1_ivt, power_split
from hevsim.cosim import BuiltinSupervisor
from hevsim.cycles import DriveCycle
from hevsim.errors import ConfigurationError, VehicleFileError
from hevsim.sim.config import SimulationConfig
from hevsim.sim.simulate import simulate
from hevsim.vehicles.model import report_only_fields

# stand, launch to 60 km/h, cruise, cruise down a 10 % hill (regeneration fills the battery
# past its start SOC), brake to a stop, stand [s], [km/h], [rad]
_T = [0.0, 2.0, 12.0, 18.0, 20.0, 34.0, 36.0, 42.0, 46.0]
_V = [0.0, 0.0, 60.0, 60.0, 60.0, 60.0, 60.0, 0.0, 0.0]
_G = [0.0, 0.0, 0.0, 0.0, -0.1, -0.1, 0.0, 0.0, 0.0]
CYCLE = DriveCycle(
    np.array(_T), np.array(_V) / 3.6, np.array(_G), name="walker", source="tests/test_every_key"
)
CONFIG = SimulationConfig(soc_correction="none", log_interval_s=10.0, on_trace_miss="ignore")
#: the engine's thermal keys act on a cold start (warm, a conventional car is the map's
#: engine whatever they are): walked warm and started soaked at 20 °C
COLD_CONFIG = CONFIG.model_copy(update={"initial_temperature_c": 20.0})
THERMAL_PREFIX = "engine_thermal."
OUTPUTS = (
    "fuel_kg",
    "fuel_l",
    "soc_final",
    "distance_km",
    "speed_error_rms_km_h",
    "speed_error_peak_km_h",
    "battery_energy_kwh",
    "wall_energy_wh_per_km",
    "engine_temperature_final_c",
)

#: Other vehicles each field may show its effect on, beside the shipped one: the hybrid's
#: rule-based parameters act only under that strategy; its idle-speed control only without
#: idle stop (with the driver's coast band its engine is never fuelled below idle speed on
#: this cycle: it stops at rest and is dragged at the regeneration speed while braking). The
#: automatic's anti-hunting wait acts only when a shift reverses the last one soon after: with
#: the coast band the walker's pedal is too steady for that unless the schedule reads it
#: almost unfiltered (then the wait takes 30 shifts down to 8).
VARIANTS: dict[str, list[dict[str, Any]]] = {
    "baseline": [{}],
    "hev": [{}, {"supervisor.strategy": "rule_based"}, {"supervisor.idle_stop": False}],
    "bev": [{}],
    "cx5_at": [{}, {"shift_schedule.pedal_filter_s": 0.05}],
    "cla250_dct": [{}, {"gearbox.kind": "amt"}, {"shift_schedule.pedal_filter_s": 0.05}],
    # the power-split's minimum run time acts when the ECMS turns to electric drive while the
    # accelerator is held: on the walker only with cheap electricity (s0 = 1)
    "prius": [{}, {"split_supervisor.ecms_equivalence_factor": 1.0}],
    "explorer_hev": [{}, {"supervisor.idle_stop": False}],
    # the series hybrid's genset starts on this short cycle only below soc_low (ECMS) or
    # under the thermostat strategy; a thermostat charging hard crosses soc_high; an ECMS
    # that values charge highly runs into soc_max_force_off, and the regeneration down the
    # hill after it toward soc_max
    "note_epower": [
        {},
        {"traction_battery.initial_soc": 0.38},
        {
            "series_supervisor.strategy": "thermostat",
            "traction_battery.initial_soc": 0.39,
            "series_supervisor.thermostat_charge_gain_w": 1e6,
        },
        {"traction_battery.initial_soc": 0.74, "series_supervisor.ecms_equivalence_factor": 9.0},
    ],
}

#: Values to try for a field, beside the generic few-per-cent steps, where a small step
#: changes nothing on a short cycle although the field is wired (a limit that must bind).
HINTS: dict[str, list[Any]] = {
    # None (no compression-ratio scaling) has no generic step: refer to a ratio below the
    # engine's own
    "engine.indicated_efficiency_reference_compression_ratio": [10.0],
    # controller periods must be whole multiples of the 1 ms communication interval
    "rates.driver_period_s": [0.002],
    "rates.local_period_s": [0.002],
    "rates.tcu_period_s": [0.016, 0.004],
    "rates.scu_period_s": [0.016, 0.004],
    # protection limits, well outside the SOC a short run reaches: put them at the start SOC
    "battery.soc_min": [0.6],
    "battery.soc_max": [0.6],
    "traction_battery.soc_min": [0.9, 0.39],
    "traction_battery.soc_max": [0.9, 0.77],
    # the Prius pack's voltage window is wider than its current limits allow for: narrow it
    # until it binds (28 modules at about 7.7 V open-circuit)
    "battery.module_voltage_min_v": [7.3],
    # the power-split's SOC floor for the engine: put it at the target, which the run crosses
    "split_supervisor.soc_engine_on": [0.6],
    "battery.module_voltage_max_v": [7.9],
    "series_supervisor.soc_high": [0.56],
    # the cell cut-off binds only on a strong draw: put it just under the loaded voltage
    "traction_battery.cell_voltage_min_v": [3.98],
    # None (from the displacement) and None (the thermostat's opening) have no generic step;
    # the idle-stop temperature just above the 20 °C soak, so the engine reaches it in the walk
    "engine_thermal.heat_capacity_j_k": [1.5e5],
    "engine_thermal.idle_stop_min_temperature_c": [21.0, 40.0],
}

#: Fields found doing nothing: the other developer's to wire. Keyed by key path; the reason
#: shows in the xfail.
NOT_WIRED: dict[str, str] = {}

#: Fields that act only while the cabin is heated from the coolant: walked with the climate
#: control on (the cabin's 22 °C set point over the 20 °C ambient asks for heat)
HEATED_FIELDS = {"engine_thermal.heater_core_conductance_w_k"}

#: Fields the built-in strategies leave inert — they never open the IVT clutch (geared neutral
#: does its work) — but a user's controller reaches through its ``clutch`` command: walked
#: with a controller that nearly releases the clutch while the car accelerates.
CLUTCH_FIELDS = {"ivt.clutch_time_constant_s", "ivt.clutch_capacity_n_m"}


class ClutchReleaser(BuiltinSupervisor):
    """The built-in strategy, with the clutch at 5 % engagement from 6 to 10 s (accelerating:
    the clutch then slips, at a torque its capacity sets)."""

    def step(self, sensors):
        commands = super().step(sensors)
        if 6.0 <= sensors.time_s < 10.0:
            commands = dataclasses.replace(commands, clutch=0.05)
        return commands


#: As NOT_WIRED, for one vehicle only.
NOT_WIRED_ON: dict[tuple[str, str], str] = {}


@pytest.fixture(scope="module", autouse=True)
def _coarse_supervisor_tables():
    """Build the SCU and ECMS tables on coarse grids: a field either changes the run or not
    at any resolution, and the fine tables cost a second per perturbed engine or IVT. The
    packer's table caches are emptied before and after and the on-disk one is off meanwhile,
    so no other test, and no later process, sees a coarse one."""
    saved_disk_cache = os.environ.get("HEVSIM_TABLE_CACHE")
    os.environ["HEVSIM_TABLE_CACHE"] = "off"
    fine_scu, fine_ecms = ivt_driveline.build_supervisor_tables, p1_ivt.build_ecms_tables
    fine_split = power_split.build_power_split_tables
    ivt_driveline.supervisor_tables.cache_clear()
    p1_ivt.ecms_tables.cache_clear()
    power_split.strategy_tables.cache_clear()
    _reference.cache_clear()
    power_split.build_power_split_tables = functools.partial(
        fine_split, n_speed=26, n_power=16, n_engine_power=12, n_engine_speed=4
    )
    ivt_driveline.build_supervisor_tables = functools.partial(
        fine_scu, n_speed=23, n_power=17, n_engine_speed=40
    )
    p1_ivt.build_ecms_tables = functools.partial(
        fine_ecms, n_speed=15, n_power=11, n_engine_speed=14, n_isa_torque=9
    )
    try:
        yield
    finally:
        if saved_disk_cache is None:
            os.environ.pop("HEVSIM_TABLE_CACHE", None)
        else:
            os.environ["HEVSIM_TABLE_CACHE"] = saved_disk_cache
        ivt_driveline.build_supervisor_tables, p1_ivt.build_ecms_tables = fine_scu, fine_ecms
        power_split.build_power_split_tables = fine_split
        ivt_driveline.supervisor_tables.cache_clear()
        p1_ivt.ecms_tables.cache_clear()
        power_split.strategy_tables.cache_clear()
        _reference.cache_clear()


def _outputs(vehicle: VehicleConfig, clutch: bool = False, cold: bool = False) -> tuple[float, ...]:
    controller = ClutchReleaser() if clutch else None
    config = COLD_CONFIG if cold else CONFIG
    s = simulate(vehicle, CYCLE, config, controller=controller).summary
    return tuple(float(s.get(k, np.nan)) for k in OUTPUTS)


@functools.lru_cache(maxsize=32)
def _reference(
    name: str, variant: int, clutch: bool = False, cold: bool = False, heated: bool = False
) -> tuple[float, ...]:
    return _outputs(_vehicle(name, variant, heated), clutch, cold)


@functools.lru_cache(maxsize=8)
def _vehicle(name: str, variant: int, heated: bool = False) -> VehicleConfig:
    vehicle = load_vehicle(name).with_updates(VARIANTS[name][variant])
    return vehicle.with_updates({"cabin.climate_control": True}) if heated else vehicle


def _changed(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return any(not (x == y or (np.isnan(x) and np.isnan(y))) for x, y in zip(a, b, strict=True))


def _leaf_paths(model: BaseModel, prefix: str = "") -> list[str]:
    """Key paths of every field, recursing into the nested parameter objects."""
    paths = []
    skip = set(model.unused_tables) if isinstance(model, VehicleConfig) else set()
    for name, info in type(model).model_fields.items():
        if name in skip:
            continue
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            paths += _leaf_paths(value, f"{prefix}{name}.")
        elif value is None and any(
            isinstance(a, type) and issubclass(a, BaseModel)
            for a in typing.get_args(info.annotation)
        ):
            continue  # a component this powertrain does not have ([isa] on the baseline)
        else:
            paths.append(prefix + name)
    return paths


def _field(vehicle: VehicleConfig, path: str):
    """(FieldInfo, current value) of a key path."""
    node: Any = vehicle
    keys = path.split(".")
    for key in keys[:-1]:
        node = getattr(node, key)
    return type(node).model_fields[keys[-1]], getattr(node, keys[-1])


def _bounds(info) -> tuple[float, float, bool, bool]:
    lo, hi, lo_open, hi_open = -np.inf, np.inf, False, False
    for meta in info.metadata:
        if getattr(meta, "ge", None) is not None:
            lo = meta.ge
        if getattr(meta, "gt", None) is not None:
            lo, lo_open = meta.gt, True
        if getattr(meta, "le", None) is not None:
            hi = meta.le
        if getattr(meta, "lt", None) is not None:
            hi, hi_open = meta.lt, True
    return lo, hi, lo_open, hi_open


def _candidates(path: str, info, value: Any) -> list[Any]:
    """Other allowed values, the smallest steps first."""
    out: list[Any] = list(HINTS.get(path, []))
    literal = [a for a in typing.get_args(info.annotation) if isinstance(a, str)]
    if typing.get_origin(info.annotation) is typing.Literal:
        out += [a for a in literal if a != value]
    elif isinstance(value, bool):
        out.append(not value)
    elif isinstance(value, str):
        out += {"tyre_size": ["245/70 R16", "235/75 R16"]}.get(path.split(".")[-1], [value + "x"])
    elif isinstance(value, int):
        lo, hi, lo_open, hi_open = _bounds(info)
        out += [v for v in (value + 1, value - 1, value * 2, value // 2) if lo <= v <= hi]
    elif isinstance(value, float):
        lo, hi, lo_open, hi_open = _bounds(info)
        steps = [value * f for f in (1.05, 0.95, 0.5, 2.0, 0.1, 10.0)] if value else []
        finite_lo = lo if np.isfinite(lo) else -1.0
        finite_hi = hi if np.isfinite(hi) else max(2.0 * abs(value), 1.0)
        steps += [finite_lo + f * (finite_hi - finite_lo) for f in (0.01, 0.1, 0.5, 0.9)]
        for v in steps:
            if (lo < v or (v == lo and not lo_open)) and (v < hi or (v == hi and not hi_open)):
                out.append(float(v))
    return [v for v in dict.fromkeys(out) if v != value]


def _walk(name: str, path: str) -> str:
    """Runs perturbations of ``path``; returns "changed", "refused" or "unchanged"."""
    tried = 0
    clutch = path in CLUTCH_FIELDS
    heated = path in HEATED_FIELDS
    for variant in range(len(VARIANTS[name])):
        base = _vehicle(name, variant, heated)
        info, value = _field(base, path)
        for candidate in _candidates(path, info, value):
            try:
                perturbed = base.with_updates({path: candidate})
            except VehicleFileError:
                continue
            for cold in (False, True) if path.startswith(THERMAL_PREFIX) else (False,):
                try:
                    outputs = _outputs(perturbed, clutch, cold)
                except ConfigurationError:  # refused when packing (e.g. a period off the tick)
                    break
                tried += 1
                if _changed(outputs, _reference(name, variant, clutch, cold, heated)):
                    return "changed"
    return "unchanged" if tried else "refused"


def _cases() -> list[Any]:
    cases = []
    for name in VARIANTS:
        vehicle = load_vehicle(name)
        for path in _leaf_paths(vehicle):
            marks = []
            why = NOT_WIRED.get(path) or NOT_WIRED_ON.get((name, path))
            if why:
                marks = [pytest.mark.xfail(strict=True, reason=f"not wired yet: {why}")]
            cases.append(pytest.param(name, path, marks=marks, id=f"{name}:{path}"))
    return cases


@pytest.mark.parametrize(("name", "path"), _cases())
def test_every_key_changes_the_run_or_is_report_only(name, path):
    vehicle = load_vehicle(name)
    report_only = report_only_fields(vehicle)
    if path in report_only:
        info, value = _field(vehicle, path)
        for candidate in _candidates(path, info, value)[:2]:
            perturbed = vehicle.with_updates({path: candidate})
            assert not _changed(_outputs(perturbed), _reference(name, 0)), (
                f"{path} is listed as report-only ({report_only[path]}) but changes the run"
            )
        return
    outcome = _walk(name, path)
    assert outcome != "unchanged", (
        f"{name}: {path} changes none of {', '.join(OUTPUTS)} for any allowed value tried; "
        "wire it, refuse it, or list it in REPORT_ONLY with the reason"
    )


@pytest.mark.parametrize("name", list(VARIANTS))
@pytest.mark.parametrize(
    "path",
    [
        "body.glider_mass_kg",
        "engine.mass_kg",
        "ivt.mass_kg",
        "isa.mass_kg",
        "battery.mass_kg",
        "motor.mass_kg",
        "traction_battery.mass_kg",
        "generator.mass_kg",
    ],
)
def test_component_masses_change_the_run_when_the_mass_is_derived(name, path):
    derived = load_vehicle(name).with_updates({"body.test_mass_kg": None})
    if path not in derived.mass_breakdown_kg:
        pytest.xfail(f"{name} has no {path.split('.')[0]}")  # strict xfail: no XPASS possible
    heavier = derived.with_updates({path: derived.mass_breakdown_kg[path] + 50.0})
    assert heavier.test_mass_kg == pytest.approx(derived.test_mass_kg + 50.0)
    assert _changed(_outputs(heavier), _outputs(derived))


def test_walker_reaches_every_parameter_object():
    paths = _leaf_paths(load_vehicle("hev"))
    for table in ("engine", "ivt", "body", "accessory", "driver", "supervisor", "rates"):
        assert any(p.startswith(table + ".") for p in paths), table
    assert "isa.max_torque_n_m" in paths and "battery.capacity_ah" in paths
    assert "name" in paths and "body.test_mass_kg" in paths
    assert not any(p.startswith("isa.") for p in _leaf_paths(load_vehicle("baseline")))
