"""Cold start in ``hevsim validate epa``: the measured FE bag 1 / FE bag 3 of the EPA file, the
model's from an extra FTP-75 run started soaked (issue 17), and ``--no-cold`` giving the
outputs as before."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import hevsim
from conftest import epa_subset
from hevsim.sim import SimulationConfig
from hevsim.validation import epa as validation
from hevsim.validation.epa import (
    BAG_WINDOWS_S,
    COLD_RUN,
    RATIO,
    SLOPE_KEY,
    SOAK_TEMPERATURE_C,
    bag_battery_energy_j,
    cold_start_config,
    validate_epa,
)
from hevsim.vehicles import epa

# (test vehicle id, first line of the record): FE bag 1 and FE bag 3 of its FTP rows, copied by
# hand from src/hevsim/data/epa/test_cars_2022_dev.csv
HAND = {
    ("7002PT7056", 2): [(16.9255, 20.9239)],  # Aston Martin DBS, line 2
    ("8EBPYUDG1-002", 1357): [(28.0403, 33.2125)],  # Mazda CX-5, line 1357
    ("CE02317", 21): [(28.9940531, 32.6562788), (29.0694262, 32.8350195)],  # BMW 430i, 21 and 23
}


@pytest.fixture(scope="module")
def records():
    return epa.read_test_cars(epa.default_test_cars_path())


def _record(records, vehicle_id, line):
    (record,) = [r for r in records if r.test_vehicle_id == vehicle_id and r.lines[0] == line]
    return record


@pytest.mark.parametrize("key", sorted(HAND))
def test_measured_ratio_is_bag1_over_bag3_test_by_test(records, key):
    ratio, n = epa.measured_bag1_bag3_ratio(_record(records, *key))
    expected = [b1 / b3 for b1, b3 in HAND[key]]
    assert n == len(expected)
    assert ratio == pytest.approx(sum(expected) / len(expected), rel=1e-12)


def test_measured_ratio_reads_the_csv_columns(records):
    # the same figures straight from the CSV, by line number (the reader's own line count)
    with epa.default_test_cars_path().open(newline="", encoding="utf-8-sig") as fh:
        reader = csv.DictReader(fh)
        rows = {}
        for row in reader:
            rows[reader.line_num] = row
    for (vehicle_id, line), bags in HAND.items():
        record = _record(records, vehicle_id, line)
        ftp = [t.line for t in record.tests if t.category == "FTP"]
        got = [(float(rows[k]["FE Bag 1"]), float(rows[k]["FE Bag 3"])) for k in ftp]
        assert got == bags


def test_a_record_without_bag_3_has_no_measured_ratio(records):
    # the Explorer HEV's FTP row has bag 1 (29.96 mpg) and no bag 3
    (explorer,) = epa.find_records(records, test_vehicle_id="NNA00004")
    assert epa.measured_fuel_economy(explorer)["ftp_bag1_mpg"] == pytest.approx(29.9550695)
    assert epa.measured_bag1_bag3_ratio(explorer) == (None, 0)


def test_measurable_records_of_the_development_half(records):
    measured = [epa.measured_bag1_bag3_ratio(r) for r in records]
    ratios = np.array([x for x, _ in measured if x is not None])
    assert ratios.size == 542  # of 782 records; 524 of them are built (487 conventional)
    # a cold start costs fuel: bag 1 below bag 3 for nearly every car (median 0.87)
    assert 0.84 < np.median(ratios) < 0.9
    assert np.mean(ratios < 1.0) > 0.98


def test_cold_start_config_starts_soaked_in_the_same_ambient():
    hot = SimulationConfig(on_trace_miss="ignore").model_dump()
    cold = SimulationConfig(**cold_start_config(hot, 25.0))
    assert cold.initial_temperature_c == 25.0
    assert cold.ambient.temperature_c == 25.0
    assert cold.ambient.pressure_kpa == SimulationConfig().ambient.pressure_kpa
    assert cold.model_dump() | {"initial_temperature_c": None, "ambient": hot["ambient"]} == hot
    assert 20.0 <= SOAK_TEMPERATURE_C <= 30.0  # the FTP's range, 40 CFR 86.130-78


# the CX-5's two records (a stepped automatic) and the Explorer HEV (a P2 hybrid)
IDS = ("8EBPYUDG1-002", "NNA00004")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return epa_subset(tmp_path_factory.mktemp("epa_cold") / "tiny.csv", IDS)


@pytest.fixture(scope="module")
def spied(tiny, tmp_path_factory):
    """The validation with cold starts (two runs side by side), every simulate_many call's
    configuration and cycles recorded."""
    calls = []
    real = validation.simulate_many

    def spy(runs, config, **kw):
        calls.append((config, [c.name for _, c in runs]))
        return real(runs, config, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(validation, "simulate_many", spy)
    try:
        out = tmp_path_factory.mktemp("out_cold")
        outcome = validate_epa(tiny, out, workers=1, threads=2, progress=False)
    finally:
        mp.undo()
    return outcome, calls


@pytest.fixture(scope="module")
def hot_only(tmp_path_factory):
    """Without cold runs, in a folder of its own: the CX-5s alone."""
    folder = tmp_path_factory.mktemp("epa_hot")
    path = epa_subset(folder / "cx5.csv", IDS[:1])
    return validate_epa(path, folder / "out", workers=1, progress=False, cold=False)


def test_one_cold_ftp75_per_record_after_the_hot_runs(spied):
    outcome, calls = spied
    n = outcome.n_built
    assert (n, outcome.n_executed) == (3, 3 * n)
    cold = [(c, names) for c, names in calls if c.initial_temperature_c is not None]
    hot = [(c, names) for c, names in calls if c.initial_temperature_c is None]
    assert sum(len(names) for _, names in cold) == n
    assert all(set(names) == {"ftp75"} for _, names in cold)
    for config, _ in cold:
        assert config.initial_temperature_c == config.ambient.temperature_c == SOAK_TEMPERATURE_C
    for config, _ in hot:  # the hot runs keep the default ambient
        assert config.ambient == SimulationConfig().ambient
    first_cold = min(i for i, (c, _) in enumerate(calls) if c.initial_temperature_c is not None)
    assert all(c.initial_temperature_c is not None for c, _ in calls[first_cold:])
    table = outcome.table
    assert set(table["cold_status"]) <= {"ok", "trace_miss"}


def test_the_predicted_ratio_is_the_cold_runs_bag_1_over_bag_3(spied, tiny):
    """Against the bags computed here from a cold run's own log (for the hybrid: less the
    regression slope times each bag's battery energy, as the hot hybrid runs)."""
    outcome, _ = spied
    table = outcome.table
    records = {r.where: r for r in epa.read_test_cars(tiny)}
    config = SimulationConfig(on_trace_miss="ignore", soc_correction="regression")
    for _, row in table.drop_duplicates("test_vehicle_id").iterrows():
        vehicle = epa.build_vehicle_config(records[row["where"]])
        run = hevsim.simulate(
            vehicle, "ftp75", config, initial_temperature=SOAK_TEMPERATURE_C, ambient=25.0
        )
        t, f, d = (run.data[k] for k in ("time_s", "fuel_mass_kg", "distance_m"))
        density = run.summary["fuel_kg"] / run.summary["fuel_l"]
        mpg = {}
        for bag in ("bag1", "bag3"):
            a, b = BAG_WINDOWS_S[bag]
            fuel_kg = np.interp(b, t, f) - np.interp(a, t, f)
            if SLOPE_KEY in run.summary:
                slope = run.summary[SLOPE_KEY] * 1e-6
                fuel_kg -= slope * bag_battery_energy_j(run, a, b)
            km = (np.interp(b, t, d) - np.interp(a, t, d)) / 1e3
            mpg[bag] = km / (fuel_kg / density) * validation.MPG_PER_KM_PER_L
        assert row["predicted_cold_ftp_bag1_mpg"] == pytest.approx(mpg["bag1"], rel=1e-9)
        assert row["predicted_cold_ftp_bag3_mpg"] == pytest.approx(mpg["bag3"], rel=1e-9)
        assert row[f"predicted_{RATIO}"] == pytest.approx(mpg["bag1"] / mpg["bag3"], rel=1e-9)
        measured, n = epa.measured_bag1_bag3_ratio(records[row["where"]])
        if measured is None:  # the Explorer HEV: no bag 3 measured
            assert np.isnan(row[f"measured_{RATIO}"]) and np.isnan(row[f"error_{RATIO}"])
        else:
            assert row[f"error_{RATIO}"] == pytest.approx(mpg["bag1"] / mpg["bag3"] - measured)
            assert row["measured_ratio_tests"] == n
    hybrid = table[table["powertrain"] == "p2_at"].iloc[0]
    assert np.isfinite(hybrid[f"predicted_{RATIO}"])


def test_the_ratio_distribution_report_and_plot(spied):
    outcome, _ = spied
    folder, table = outcome.folder, outcome.table
    summary = json.loads((folder / "summary.json").read_text())
    ratio = summary[RATIO]
    assert ratio == outcome.cold_start
    assert ratio["soak_temperature_c"] == SOAK_TEMPERATURE_C
    both = table.dropna(subset=[f"measured_{RATIO}", f"predicted_{RATIO}"])
    assert ratio["all"]["n"] == len(both) == 2  # the CX-5s; the Explorer has no bag 3
    assert ratio["kind"]["conventional"]["n"] == 2 and ratio["kind"]["hybrid"] == {"n": 0}
    e = both[f"predicted_{RATIO}"] - both[f"measured_{RATIO}"]
    assert ratio["all"]["median_signed_error"] == pytest.approx(np.median(e))
    q1, q3 = np.percentile(both[f"measured_{RATIO}"], [25, 75])
    assert (ratio["all"]["measured_q1"], ratio["all"]["measured_q3"]) == pytest.approx((q1, q3))
    report = (folder / "report.md").read_text()
    assert "## Cold start: bag 1 / bag 3" in report
    assert "| kind conventional | 2 |" in report
    assert (folder / "scatter_bag_ratio.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_cold_runs_no_cold_run_and_the_hot_figures_are_unchanged(spied, hot_only):
    outcome, _ = spied
    old = hot_only.table
    assert hot_only.cold_start is None and hot_only.n_executed == 2 * hot_only.n_built == 4
    assert not any(RATIO in c or c.startswith("cold_") for c in old.columns)
    # the hot columns of the cold validation (run two at a time, cold runs in the same
    # worker): the same figures to the last bit
    cx5 = outcome.table[outcome.table["test_vehicle_id"] == IDS[0]][list(old.columns)]
    assert len(cx5) == 2
    assert cx5.drop(columns="where").reset_index(drop=True).equals(old.drop(columns="where"))
    assert COLD_RUN not in (hot_only.folder / "runs.jsonl").read_text()
    assert not (hot_only.folder / "scatter_bag_ratio.png").exists()
    assert "Cold start" not in (hot_only.folder / "report.md").read_text()


def test_the_command_prints_the_ratio_and_skips_it_with_no_cold(spied, tiny):
    from typer.testing import CliRunner

    from hevsim import cli

    outcome, _ = spied
    args = ["validate", "epa", str(tiny), "--out", str(outcome.folder), "--workers", "1"]
    args += ["--no-progress"]
    folder = outcome.folder
    cold_summary = json.loads((folder / "summary.json").read_text())
    cold_report = (folder / "report.md").read_text()
    runner = CliRunner()
    hot = runner.invoke(cli.app, [*args, "--no-cold"])
    assert hot.exit_code == 0, hot.output
    assert "0 runs now, 6 found done" in hot.output
    assert "bag1/bag3" not in hot.output and "scatter_bag_ratio.png" not in hot.output
    # --no-cold writes the outputs as before: no cold columns, summary entry or section
    import pandas as pd

    table = pd.read_csv(folder / "table.csv")
    assert not any(RATIO in c or c.startswith("cold_") for c in table.columns)
    old_columns = [c for c in outcome.table.columns if c in table.columns]
    assert old_columns == list(table.columns)
    hot_summary = json.loads((folder / "summary.json").read_text())
    assert {k: v for k, v in cold_summary.items() if k != RATIO} == hot_summary
    hot_report = (folder / "report.md").read_text()
    assert "Cold start" not in hot_report and cold_report.startswith(hot_report)
    done = runner.invoke(cli.app, args)
    assert done.exit_code == 0, done.output
    assert "0 runs now, 9 found done" in done.output
    s = outcome.cold_start["kind"]["conventional"]
    line = (
        f"bag1/bag3 ratio (conventional), cold start at 25 °C: measured {s['measured_median']:.3f}"
    )
    assert line in done.output
    assert "scatter_bag_ratio.png" in done.output


def _study():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "thermal_study.py"
    spec = importlib.util.spec_from_file_location("thermal_study", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_thermal_study_reads_thermal_channels_by_name_when_the_log_has_them():
    """benchmarks/thermal_study.py on a made-up SC03 log: an engine temperature that reaches
    70 °C at 200 s, a climate power channel, the engine stopped for 30 s at rest."""
    from types import SimpleNamespace

    from hevsim.cycles import builtin_cycle

    study = _study()
    t = np.arange(0.0, 601.0)
    speed = np.where((t > 100) & (t < 500), 10.0, 0.0)
    engine = np.where((t >= 520) & (t < 550), 0.0, 80.0)
    data = {
        "time_s": t,
        "vehicle_speed_m_s": speed,
        "engine_speed_rad_s": engine,
        "engine_temperature_c": np.minimum(25.0 + 0.225 * t, 90.0),
        "climate_power_w": np.full_like(t, 2500.0),
    }
    summary = {"fuel_economy_mpg_us": 20.0, "speed_error_peak_km_h": 1.0}
    summary |= {"fuel_economy_km_per_l": 8.5, "duration_s": 600.0}
    result = SimpleNamespace(
        summary=summary, data=data, audit={"accessory_j": 6e5}, cycle=builtin_cycle("sc03")
    )
    row = study.case_figures(result)
    assert row["engine_temp_channel"] == "engine_temperature_c"
    assert row["time_to_warm_s"] == 200.0  # 25 + 0.225 * 200 = 70 °C
    assert row["engine_temp_end_c"] == pytest.approx(90.0)
    assert row["climate_w"] == 2500.0 and row["accessory_w"] == 1000.0
    assert row["idle_stop_s"] == pytest.approx(30.0)
    assert row["km_per_l"] == 8.5 and not row["corrected"]
    del data["engine_temperature_c"], data["climate_power_w"]
    bare = study.case_figures(result)
    assert "time_to_warm_s" not in bare and "climate_w" not in bare
    assert "| - | 30 | 1000 | - |" in study.markdown([{"vehicle": "v", "case": "c"} | bare], [])
