"""The battery-electric architecture (issue "One core, many powertrains", item 7): the 2022
Nissan LEAF 40 kWh of the EPA test-car list follows FTP-75, HWFET, WLTC 3b and US06 within the
cycle tolerance, its energy audit closes, and its consumption is compared with the EPA's
measurement of the same test vehicle (KWB115) — a check, never an input.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hevsim
from hevsim.architectures import ARCHITECTURES
from hevsim.errors import VehicleFileError

BEV_CYCLES = ("ftp75", "hwfet", "wltc3b", "us06")

#: EPA 2022 test-car list, KWB115: unadjusted MPGe of the charge-depleting UDDS and HWFET tests
#: (harmonic means of the two configurations), as wall energy per distance [Wh/km]:
#: 33 705 Wh per gallon-equivalent / MPGe / 1.609344 km per mile
EPA_MPGE = {"udds": (174.0, 177.1), "hwfet": (141.1, 141.3)}


def epa_wall_wh_per_km(cycle: str) -> float:
    mpge = EPA_MPGE[cycle]
    harmonic = len(mpge) / sum(1.0 / m for m in mpge)
    return 33705.0 / harmonic / 1.609344


@pytest.fixture(scope="module")
def bev_runs():
    runs = {}
    for cycle in (*BEV_CYCLES, "udds"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a missed trace would warn: fail instead
            runs[cycle] = hevsim.simulate("bev", cycle)
    return runs


def test_bev_is_an_architecture_of_its_own():
    vehicle = hevsim.load_vehicle("bev")
    assert vehicle.architecture_name == "bev" and "bev" in ARCHITECTURES
    assert not vehicle.architecture.has_engine and not vehicle.is_hybrid
    assert vehicle.test_mass_kg == pytest.approx(3875 * 0.45359237, abs=0.1)  # EPA ETW


@pytest.mark.slow
@pytest.mark.parametrize("cycle", BEV_CYCLES)
def test_bev_follows_the_cycle_and_its_audit_closes(bev_runs, cycle):
    s = bev_runs[cycle].summary
    assert s["trace_miss_time_s"] == 0.0
    assert s["speed_error_peak_km_h"] < s["trace_tolerance_km_h"]
    assert abs(s["audit_residual_fraction"]) < 1e-6
    assert s["distance_km"] == pytest.approx(s["cycle_distance_km"], rel=5e-3)
    assert s["energy_consumption_wh_per_km"] > 0.0
    assert_allclose(s["energy_consumption_kwh_per_100km"], s["energy_consumption_wh_per_km"] / 10)
    assert s["soc_final"] < s["soc_initial"]


@pytest.mark.slow
def test_bev_audit_terms_are_its_own(bev_runs):
    audit = bev_runs["ftp75"].audit
    assert audit["fuel_j"] == 0.0 and audit["engine_loss_j"] == 0.0 and audit["ivt_loss_j"] == 0.0
    assert audit["regenerated_j"] > 0.0 and audit["isa_loss_j"] > 0.0
    # the battery delivers what the wheels, the losses and the accessory take
    sinks = sum(audit[k] for k in ("accessory_j", "final_drive_loss_j", "brakes_j", "aero_j"))
    assert audit["battery_chemical_j"] > sinks


@pytest.mark.slow
def test_bev_regenerates_while_braking_and_blends_the_friction_brakes(bev_runs):
    r = bev_runs["ftp75"]
    braking = r["brake_pedal"] > 0.05
    moving = r["vehicle_speed_m_s"] > 3.0
    assert np.mean(r["isa_torque_n_m"][braking & moving] < 0.0) > 0.9
    assert r.summary["regenerated_kwh"] > 0.5

    # US06's harder stops exceed the regeneration limit: the friction brakes take the rest.
    # Counted where regeneration is on (above its cut-out speed; below it, and holding the car
    # at rest, the friction brakes do all the work on any cycle)
    def blended_j(r):
        d = r.data
        above = d["vehicle_speed_m_s"] * 3.6 > r.vehicle.ev_supervisor.regen_min_vehicle_speed_km_h
        power_w = d["brake_torque_n_m"] * d["vehicle_speed_m_s"] / r.vehicle.body.wheel_radius_m
        return float(np.sum((power_w[:-1] * np.diff(d["time_s"]))[above[:-1]]))

    assert blended_j(bev_runs["us06"]) > 10 * blended_j(bev_runs["ftp75"])
    assert blended_j(bev_runs["us06"]) > 0.1e6


@pytest.mark.slow
@pytest.mark.parametrize("cycle", ["udds", "hwfet"])
def test_bev_consumption_against_the_epa_measurement(bev_runs, cycle):
    """The prediction against the EPA's measured wall energy of the same test vehicle. The
    band is the honest state of the model (README: the machine map is the Insight motor's,
    scaled): within 25 %, and above the measurement, as the scaled map's no-load losses make it."""
    predicted = bev_runs[cycle].summary["wall_energy_wh_per_km"]
    measured = epa_wall_wh_per_km(cycle)
    assert measured == pytest.approx({"udds": 119.3, "hwfet": 148.3}[cycle], abs=0.2)
    assert abs(predicted / measured - 1.0) < 0.25


def test_bev_file_refuses_tables_it_does_not_use(tmp_path):
    text = hevsim.vehicles.vehicle_text("bev")[1]
    path = tmp_path / "bev_with_engine.toml"
    path.write_text(text + "\n[engine]\nbore_mm = 92.0\n")
    with pytest.raises(VehicleFileError, match=r"does not use the table\(s\) \[engine\]"):
        hevsim.load_vehicle(path)
    path.write_text(text.replace("[reduction]", "[reduction_x]"))
    with pytest.raises(VehicleFileError, match="reduction"):
        hevsim.load_vehicle(path)


def test_step_interface_refuses_the_ivt_commands_on_the_bev_clearly():
    from hevsim.cosim import Commands
    from hevsim.cosim.step import ControllerError

    class Nothing:
        name, period_s = "nothing", 0.008

        def reset(self, vehicle, cycle): ...

        def step(self, s):
            return Commands(0.0, 0.0, 0.0)

    with pytest.raises(ControllerError, match="'bev' takes no command 'engine_torque_n_m'"):
        hevsim.simulate("bev", "udds", controller=Nothing())


def test_bev_through_the_faces(tmp_path):
    """A battery-electric run prints, saves, plots and reports like any other; the figures that
    need an engine say it has none instead of failing."""
    from typer.testing import CliRunner

    from hevsim import cli

    runner = CliRunner()
    out = tmp_path / "bev.hevsim"
    result = runner.invoke(
        cli.app, ["run", "-v", "bev", "-c", "jp1015", "--out", str(out), "--plot", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    assert "energy, at the wall" in result.stdout and "Wh/km" in result.stdout
    assert "fuel economy" not in result.stdout
    figures = sorted(p.name for p in tmp_path.glob("*.png"))
    assert figures == ["bev_jp1015_score.png", "bev_jp1015_soc.png", "bev_jp1015_speed.png"]
    for kind in ("engine", "fuel", "isa", "energy", "soc"):
        r = runner.invoke(
            cli.app, ["plot", str(out), "--kind", kind, "--out", str(tmp_path / kind)]
        )
        assert r.exit_code == 0, (kind, r.output)
    r = runner.invoke(cli.app, ["report", str(out), "--out", str(tmp_path / "r.html")])
    assert r.exit_code == 0, r.output
    assert "energy, at the battery" in (tmp_path / "r.html").read_text(encoding="utf-8")


def test_plant_fmu_of_the_bev_takes_motor_and_brake_commands(tmp_path):
    from fmpy import read_model_description
    from typer.testing import CliRunner

    from hevsim import cli

    out = tmp_path / "bev.fmu"
    r = CliRunner().invoke(
        cli.app, ["fmu", "export", "-v", "bev", "-c", "jp1015", "--out", str(out)]
    )
    assert r.exit_code == 0, r.output
    md = read_model_description(str(out), validate=True)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert inputs == ["motor_torque_n_m", "brake_torque_n_m"]
    assert {"soc", "motor_torque_measured_n_m", "motor_torque_max_n_m"} <= outputs
    assert "engine_speed_rad_s" not in outputs
