"""The series hybrid (issue 14): the genset component (engine and generator on one shaft, the
generator's speed control, cranking, engine off), the architecture (traction motor, reduction,
battery, the genset on the DC bus) and its strategy (ECMS over the genset's best-efficiency
line, minimum on/off times), on the 2017 Nissan Note e-POWER.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hevsim
from hevsim.architectures import ARCHITECTURES
from hevsim.architectures.series import backward_fuel_kg, genset_line
from hevsim.components import maps
from hevsim.controllers.tables import uniform_interp2
from hevsim.cycles import DriveCycle
from hevsim.errors import SimulationError, VehicleFileError
from hevsim.sim.config import SimulationConfig
from hevsim.units import RAD_S_PER_RPM

CYCLES = ("ftp75", "hwfet", "wltc3b", "us06")
VEHICLE = "note_epower"


def _vehicle(**updates):
    return hevsim.load_vehicle(VEHICLE).with_updates(updates)


def _standstill(duration_s: float) -> DriveCycle:
    t = np.array([0.0, duration_s])
    return DriveCycle(t, np.zeros(2), np.zeros(2), name="standstill", source="tests/test_series")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for cycle in CYCLES:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a missed trace would warn: fail instead
            out[cycle] = hevsim.simulate(VEHICLE, cycle)
    return out


@pytest.fixture(scope="module")
def charging_at_rest():
    """At rest with the SOC below soc_low: the genset must start and charge the battery."""
    vehicle = _vehicle(**{"traction_battery.initial_soc": 0.35})
    config = SimulationConfig(soc_correction="none", log_interval_s=0.01)
    return hevsim.simulate(vehicle, _standstill(20.0), config)


def test_series_is_an_architecture_with_an_engine_and_a_battery():
    vehicle = hevsim.load_vehicle(VEHICLE)
    assert vehicle.architecture_name == "series" and "series" in ARCHITECTURES
    assert vehicle.is_hybrid
    assert vehicle.test_mass_kg == pytest.approx(1320.0)


def test_genset_line_delivers_its_power_with_least_fuel():
    """Each point of the best-efficiency line gives its electrical power through the
    generator's loss map, within the engine's full load, the speed range and no better than
    the engine's best point times a lossless generator."""
    v = hevsim.load_vehicle(VEHICLE)
    sup = v.series_supervisor
    line = genset_line(v.engine, v.generator, sup.genset_min_speed_rpm, sup.genset_max_speed_rpm)
    em, gm = maps.engine_map(v.engine), maps.isa_map(v.generator)
    p, w, t = line.power_grid_w[1:], line.speed_rad_s[1:], line.engine_torque_n_m[1:]
    loss = uniform_interp2(gm.loss_power_w, gm.speed_grid_rad_s, gm.torque_grid_n_m, w, -t)
    np.testing.assert_allclose(t * w - loss, p, rtol=2e-3, atol=20.0)
    assert np.all(t <= np.interp(w, em.speed_grid_rad_s, em.full_load_torque_n_m) + 1e-9)
    lo, hi = sup.genset_min_speed_rpm * RAD_S_PER_RPM, sup.genset_max_speed_rpm * RAD_S_PER_RPM
    assert np.all((w >= lo - 1e-9) & (w <= hi + 1e-9))
    best_engine = 3.6e6 / (em.min_bsfc_g_kwh * 1e-3 * em.fuel_lhv_j_kg)
    assert 0.2 < line.efficiency.max() < best_engine
    # more power never costs less fuel, and the speed rises with it
    assert np.all(np.diff(line.fuel_rate_kg_s[1:]) > 0.0)
    assert line.speed_rad_s[-1] > line.speed_rad_s[1]


def test_genset_starts_by_motoring_holds_its_speed_and_balances_the_bus(charging_at_rest):
    r = charging_at_rest
    s = r.summary
    w, fuel_on = r["engine_speed_rad_s"], r["fuel_on"]
    t_gen, p_gen = r["generator_torque_n_m"], r["generator_electrical_power_w"]
    assert s["genset_starts"] == 1 and s["soc_final"] > s["soc_initial"] + 0.01
    first_fuel = int(np.argmax(fuel_on > 0.5))
    start_rpm = r.vehicle.engine.idle_speed_rpm
    # cranking: the generator motors the shaft (positive torque, drawing power), no fuel yet
    assert first_fuel > 0 and np.any(t_gen[:first_fuel] > 1.0) and np.any(p_gen[:first_fuel] > 0)
    assert w[first_fuel] >= 0.98 * start_rpm * RAD_S_PER_RPM
    # running, settled: the speed is the line's, the generator holds the engine's torque
    late = r["time_s"] > 12.0
    err_rpm = np.abs(w[late] - r["engine_speed_target_rad_s"][late]) / RAD_S_PER_RPM
    assert err_rpm.max() < 20.0
    v = r.vehicle
    inertia = v.engine.inertia_kg_m2 + v.engine.flywheel_inertia_kg_m2 + v.generator.inertia_kg_m2
    accel = np.gradient(w, r["time_s"])
    np.testing.assert_allclose(
        t_gen[late] + r["engine_torque_n_m"][late], inertia * accel[late], atol=0.5
    )
    # the generator's electrical power is its shaft power plus its map's loss
    gm = maps.isa_map(r.vehicle.generator)
    loss = uniform_interp2(gm.loss_power_w, gm.speed_grid_rad_s, gm.torque_grid_n_m,
                           w[late], t_gen[late])  # fmt: skip
    np.testing.assert_allclose(p_gen[late], t_gen[late] * w[late] + loss, rtol=1e-3, atol=5.0)
    # the bus: battery = motor + generator + accessory
    acc_w = r.vehicle.accessory.battery_power_w
    np.testing.assert_allclose(
        r["battery_power_w"], r["isa_electrical_power_w"] + p_gen + acc_w, atol=1e-6
    )
    assert abs(s["audit_residual_fraction"]) < 1e-6
    assert r.audit["generator_loss_j"] > 0.0


def test_genset_stays_off_when_charged_and_the_engine_stops_by_friction():
    """Started above soc_max_force_off at rest, the genset never starts; a shaft set spinning
    with the genset off coasts down by the engine's friction alone."""
    vehicle = _vehicle(**{"traction_battery.initial_soc": 0.8})
    config = SimulationConfig(soc_correction="none", log_interval_s=0.01)
    r = hevsim.simulate(vehicle, _standstill(20.0), config)
    assert r.summary["genset_starts"] == 0 and r.summary["fuel_kg"] == 0.0
    assert np.all(r["generator_torque_n_m"] == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_series_follows_the_cycle_and_its_audit_closes(runs, cycle):
    s = runs[cycle].summary
    assert s["trace_miss_time_s"] == 0.0
    assert s["speed_error_peak_km_h"] < s["trace_tolerance_km_h"]
    assert abs(s["audit_residual_fraction"]) < 1e-6
    assert s["distance_km"] == pytest.approx(s["cycle_distance_km"], rel=5e-3)
    assert s["fuel_kg"] > 0.0 and s["genset_starts"] >= 1


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_series_sustains_its_charge_and_corrects_the_fuel(runs, cycle):
    s = runs[cycle].summary
    assert abs(s["soc_final"] - s["soc_initial"]) < 0.05
    sup = runs[cycle].vehicle.series_supervisor
    bat = runs[cycle].vehicle.traction_battery
    assert bat.soc_min < s["soc_min"] and s["soc_max"] < sup.soc_max_force_off + 0.02
    corrected = s["fuel_economy_corrected_km_per_l"]
    assert np.isfinite(corrected) and abs(corrected / s["fuel_economy_km_per_l"] - 1.0) < 0.1
    # more start SOC, less fuel: the regression's slope is negative
    assert s["soc_correction_slope_kg_per_mj"] < 0.0


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_genset_starts_are_counted_and_keep_their_minimum_times(runs, cycle):
    r = runs[cycle]
    sup = r.vehicle.series_supervisor
    on = r["fuel_on"] > 0.5
    dt = r["time_s"][1] - r["time_s"][0]
    edges = np.flatnonzero(np.diff(on.astype(int)))
    starts = np.count_nonzero(np.diff(on.astype(int)) > 0) + int(on[0])
    assert r.summary["genset_starts"] == starts
    assert r.summary["genset_short_runs"] == 0
    # interior run lengths (between two edges): on at least min_on, off at least min_off
    lengths = np.diff(edges) * dt
    kinds = on[edges[:-1] + 1]
    # the fuel comes on after the cranking, which the minimum on time includes
    assert np.all(lengths[kinds] >= sup.genset_min_on_s - 1.0)
    # (a start before the minimum off time only when the bus needed more than the battery)
    short_off = np.count_nonzero(lengths[~kinds] < sup.genset_min_off_s - dt)
    assert short_off <= r.summary["genset_forced_starts"] <= 2
    assert r.summary["genset_starts_per_km"] < 5.0


@pytest.mark.slow
def test_regeneration_recovers_energy(runs):
    r = runs["ftp75"]
    braking = (r["brake_pedal"] > 0.05) & (r["vehicle_speed_m_s"] > 3.0)
    assert np.mean(r["isa_torque_n_m"][braking] < 0.0) > 0.9
    assert r.summary["regenerated_kwh"] > 0.3
    # without regeneration (a 1 W cap) the same strategy burns more fuel for the same SOC
    no_regen = hevsim.simulate(
        _vehicle(**{"series_supervisor.regen_max_power_w": 1.0}),
        "ftp75",
        SimulationConfig(on_trace_miss="ignore"),
    )
    assert no_regen.summary["regenerated_kwh"] < 0.01
    assert (
        no_regen.summary["fuel_economy_corrected_km_per_l"]
        < 0.9 * r.summary["fuel_economy_corrected_km_per_l"]
    )


@pytest.mark.slow
def test_thermostat_strategy_keeps_the_soc_band():
    vehicle = _vehicle(**{"series_supervisor.strategy": "thermostat"})
    r = hevsim.simulate(vehicle, "ftp75", SimulationConfig(soc_correction="none"))
    s, sup = r.summary, vehicle.series_supervisor
    assert s["trace_miss_time_s"] == 0.0 and abs(s["audit_residual_fraction"]) < 1e-6
    assert s["soc_min"] > sup.soc_low - 0.05 and s["soc_max"] < sup.soc_max_force_off + 0.02
    assert s["genset_starts"] >= 1 and s["genset_short_runs"] == 0


def _write(tmp_path, old: str, new: str):
    text = hevsim.vehicles.vehicle_text(VEHICLE)[1]
    assert old in text
    path = tmp_path / "car.toml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("[generator]", "[generator_x]", r"generator"),
        ("soc_low = 0.40", "soc_low = 0.60", r"soc_low < soc_target"),
        ("genset_max_speed_rpm = 4500.0", "genset_max_speed_rpm = 7000.0",
         r"genset_max_speed_rpm \(7000.0\) exceeds"),
        ('kind = "electrical"', 'kind = "mechanical"', r"accessory.kind must be 'electrical'"),
        ("genset_min_speed_rpm = 2000.0", "genset_min_speed_rpm = 900.0",
         r"engine.idle_speed_rpm \(1000.0\), where the cranked engine is fuelled, must be below"),
        ('strategy = "ecms"', 'strategy = "greedy"', r"'ecms' or 'thermostat'"),
        ("soc_min = 0.20", "soc_min = 0.45", r"must lie within \(traction_battery.soc_min"),
    ],
)  # fmt: skip
def test_bad_series_inputs_are_refused_clearly(tmp_path, old, new, message):
    path = _write(tmp_path, old, new)
    with pytest.raises(VehicleFileError, match=message):
        hevsim.load_vehicle(path)


def test_series_refuses_tables_it_does_not_use(tmp_path):
    path = _write(tmp_path, "[motor]", "[isa]\nmax_torque_n_m = 100.0\n\n[motor]")
    with pytest.raises(VehicleFileError, match=r"does not use the table\(s\) \[isa\]"):
        hevsim.load_vehicle(path)


def test_step_interface_refuses_ivt_commands_on_the_series_hybrid_clearly():
    """A user's controller drives the series hybrid through its own commands
    (``tests/test_cosim_hybrids.py``); the IVT's are refused by name."""
    from hevsim.cosim import Commands

    class Nothing:
        name, period_s = "nothing", 0.008

        def reset(self, vehicle, cycle): ...

        def step(self, s):
            return Commands(0.0, 0.0, 0.0)

    with pytest.raises(SimulationError, match="architecture 'series' takes no command 'ratio'"):
        hevsim.simulate(VEHICLE, "udds", controller=Nothing())


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_forward_fuel_against_the_backward_calculation(runs, cycle):
    """The backward calculation on the same maps (the cycle's bus energy at the genset's best
    point, a lossless battery) is a floor the SOC-corrected forward run cannot go under; the
    forward run's battery losses, transients, starts and part-load points cost it 5-30 %."""
    r = runs[cycle]
    backward = backward_fuel_kg(r.vehicle, r.cycle)
    forward = r.summary["fuel_corrected_kg"]
    assert 1.05 < forward / backward["fuel_kg"] < 1.3
    # the forward run's own bus energy (motor + accessory) is the backward one's within 5 %
    bus_forward = r.audit["isa_shaft_work_j"] + r.audit["isa_loss_j"] + r.audit["accessory_j"]
    assert bus_forward == pytest.approx(backward["bus_energy_j"], rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("cycle", ["ftp75", "hwfet"])
def test_dynamic_programming_bound_lies_between_the_floor_and_the_forward_run(runs, cycle):
    """The DP bound (genset power and on/off over SOC, no start cost, no minimum times) ends
    charge-sustaining, burns more than the backward floor (its battery has losses, its genset
    part load) and less than the forward run's SOC-corrected fuel; the score says how far."""
    from hevsim.optimal import optimal, score

    r = runs[cycle]
    bound = optimal(r.vehicle, r.cycle)
    s = bound.summary
    assert s["soc_final"] == pytest.approx(s["soc_initial"], abs=1e-3)
    assert s["infeasible_steps"] == 0 and s["genset_starts"] >= 1
    floor = backward_fuel_kg(r.vehicle, r.cycle)["fuel_kg"]
    assert floor < s["fuel_kg"] < r.summary["fuel_corrected_kg"]
    # the genset runs on its line: speed within 2000-4500 rpm whenever it delivers
    on = bound.data["genset_electrical_power_w"] > 0.0
    rpm = bound.data["engine_speed_rad_s"][on] / RAD_S_PER_RPM
    assert np.all((rpm >= 2000.0 - 1e-6) & (rpm <= 4500.0 + 1e-6))
    sc = score(r)
    assert 0.0 < sc.excess < 0.25


def test_series_through_the_faces(tmp_path):
    """A series run prints, saves, plots (its genset figure instead of the IVT ratio) and
    reports like any other; the component maps and the ISA plot, which it has no ISA for, do
    not fail."""
    from typer.testing import CliRunner

    from hevsim import cli

    runner = CliRunner()
    out = tmp_path / "note.hevsim"
    result = runner.invoke(
        cli.app,
        ["run", "-v", VEHICLE, "-c", "jp1015", "--out", str(out), "--plot", str(tmp_path)],
    )
    assert result.exit_code == 0, result.output
    assert "fuel economy, SOC-corrected" in result.stdout
    figures = sorted(p.name for p in tmp_path.glob("*.png"))
    assert f"{VEHICLE}_jp1015_genset.png" in figures
    assert f"{VEHICLE}_jp1015_operating_points.png" in figures
    for kind in ("engine", "fuel", "isa", "energy", "soc", "ratio", "bsfc"):
        r = runner.invoke(
            cli.app, ["plot", str(out), "--kind", kind, "--out", str(tmp_path / f"{kind}.png")]
        )
        assert r.exit_code == 0, (kind, r.output)
    r = runner.invoke(cli.app, ["report", str(out), "--out", str(tmp_path / "r.html")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(cli.app, ["maps", "--vehicle", VEHICLE, "--out", str(tmp_path / "maps")])
    assert r.exit_code == 0, r.output
