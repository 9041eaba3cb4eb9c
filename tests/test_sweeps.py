"""Design sweeps: the sweep file, sampling, local and Dask execution, failures, resume, plots.

The runs use a 60-s cycle written as CSV into the test's folder (sweeps take cycles by name or
path) and the shipped vehicles; the Dask test starts a real two-worker LocalCluster.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
from typer.testing import CliRunner

import hevsim
from hevsim.sweeps import (
    STANDARD_OUTPUTS,
    SUMMARY_KEYS,
    SweepSpecError,
    latin_hypercube,
    load_sweep,
    pareto_front,
    read_results,
    run_key,
    run_sweep,
    sweep_from_dict,
)
from hevsim.sweeps import runner as runner_module
from hevsim.sweeps.cli import sweep_app
from hevsim.sweeps.store import JOURNAL, read_journal

SHORT_CSV = """# 60-s test cycle: idle, 0-50 km/h, cruise, brake, idle
time_s,speed_km_h
0,0
5,0
20,50
35,50
50,0
60,0
"""

#: columns that differ between two executions of the same runs
TIMING = ["kernel_time_s", "wall_time_s"]


@pytest.fixture()
def short_csv(tmp_path) -> Path:
    path = tmp_path / "short60.csv"
    path.write_text(SHORT_CSV)
    return path


def write_spec(folder: Path, text: str) -> Path:
    path = folder / "sweep.toml"
    path.write_text(text)
    return path


HEV_SPEC = """
name = "hev_small"
vehicle = "hev"
cycles = ["short60.csv"]
method = "list"
soc_correction = true
outputs = ["fuel_l_per_100km"]

[parameters]
"battery.capacity_ah" = { values = [4.0, 6.0, 8.0] }
"isa.max_power_motoring_w" = { values = [12000.0, 15000.0, 18000.0] }

[derived]
"isa.max_power_generating_w" = { from = "isa.max_power_motoring_w", scale = 1.1666666667 }
"""


# ---------------------------------------------------------------- sampling


def test_lhs_reproducible_with_a_seed_and_stratified():
    a = latin_hypercube(12, 3, seed=7)
    b = latin_hypercube(12, 3, seed=7)
    c = latin_hypercube(12, 3, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert a.shape == (12, 3)
    assert a.min() >= 0.0 and a.max() < 1.0
    for col in a.T:  # exactly one point in every twelfth of every axis
        np.testing.assert_array_equal(np.sort(np.floor(col * 12).astype(int)), np.arange(12))
    # columns are paired at random, not along the diagonal
    assert not np.array_equal(np.argsort(a[:, 0]), np.argsort(a[:, 1]))
    with pytest.raises(ValueError, match="n_samples"):
        latin_hypercube(0, 2, seed=0)


def test_lhs_sweep_samples_the_box_stratified(short_csv):
    data = {
        "vehicle": "hev",
        "cycles": [str(short_csv)],
        "method": "lhs",
        "samples": 10,
        "seed": 3,
        "parameters": {
            "battery.capacity_ah": {"min": 3.0, "max": 9.0},
            "battery.n_modules": {"min": 15, "max": 25},
        },
    }
    s1 = sweep_from_dict(data)
    s2 = sweep_from_dict(data)
    assert s1.variants == s2.variants
    cap = np.array([v["battery.capacity_ah"] for v in s1.variants])
    assert len(cap) == 10
    np.testing.assert_array_equal(np.sort(np.floor((cap - 3.0) / 0.6).astype(int)), np.arange(10))
    modules = [v["battery.n_modules"] for v in s1.variants]
    assert all(isinstance(m, int) and 15 <= m <= 25 for m in modules)
    other = sweep_from_dict({**data, "seed": 4})
    assert other.variants != s1.variants


def test_grid_is_the_full_product_last_parameter_fastest(short_csv):
    s = sweep_from_dict(
        {
            "vehicle": "hev",
            "cycles": [str(short_csv), "hwfet"],
            "method": "grid",
            "parameters": {
                "battery.capacity_ah": {"min": 3.0, "max": 9.0, "n": 4},
                "isa.max_power_motoring_w": {"values": [10e3, 25e3]},
            },
            "derived": {"isa.max_torque_n_m": {"from": "isa.max_power_motoring_w", "scale": 0.01}},
        }
    )
    assert len(s.variants) == 8 and s.n_runs == 16
    caps = [v["battery.capacity_ah"] for v in s.variants]
    np.testing.assert_allclose(caps, [3, 3, 5, 5, 7, 7, 9, 9])
    np.testing.assert_allclose([v["isa.max_torque_n_m"] for v in s.variants[:2]], [100, 250])
    assert s.variant_vehicle(7).battery.capacity_ah == 9.0
    assert s.variant_vehicle(7).isa.max_torque_n_m == 250.0
    assert s.input_columns == (
        "battery.capacity_ah",
        "isa.max_power_motoring_w",
        "isa.max_torque_n_m",
    )


def test_pareto_front_by_hand():
    # maximise a, minimise b: (3, 1) beats (2, 2); (1, 0) and (4, 5) are on the front
    a = [3.0, 2.0, 1.0, 4.0, np.nan, 3.0]
    b = [1.0, 2.0, 0.0, 5.0, 0.0, 1.0]
    mask = pareto_front(a, b, (True, False))
    np.testing.assert_array_equal(mask, [True, False, True, True, False, False])


# ---------------------------------------------------------------- validation


BAD_SPECS = [
    # (change to a valid dict, text the message must hold)
    ({"parameters": {"battery.capacity_ahh": {"values": [5.0]}}}, "battery.capacity_ahh"),
    ({"parameters": {"battery.capacity_ah": {"min": 9.0, "max": 3.0, "n": 3}}}, "empty range"),
    ({"parameters": {"battery.capacity_ah": {"values": []}}}, "values is empty"),
    (
        {"parameters": {"battery.capacity_ah": {"values": [6.0, 600.0]}}},
        r"battery.capacity_ah.*allowed range \(0, 500\]",
    ),
    ({"parameters": {"battery.capacity_ah": {"min": 1.0, "max": 900.0, "n": 2}}}, "ah.*max"),
    ({"parameters": {"battery.capacity_ah": {"min": 1.0, "max": 9.0}}}, "capacity_ah.*n"),
    ({"vehicle": "baseline"}, "battery.capacity_ah.*no such key path in vehicle 'baseline'"),
    ({"bogus": 1}, "bogus: unknown key"),
    ({"outputs": ["fuel_economy_kmpl"]}, "outputs.*fuel_economy_kmpl"),
    ({"method": "lhs"}, "samples"),
    ({"method": "spiral"}, "method"),
    ({"simulation": {"rtol": 1.0}}, "simulation.rtol"),
    ({"cycles": ["no_such_cycle"]}, r"cycles\[0\]"),
    ({"derived": {"isa.max_torque_n_m": {"from": "body.test_mass_kg"}}}, "derived.*isa.max"),
    ({"pareto": ["fuel_economy_km_per_l:max"]}, "pareto"),
    (
        {"parameters": {"simulation.rtol": {"values": [1e-4, 1e-3]}}},
        "simulation.rtol.*not a run setting a sweep can vary.*simulation.ambient.temperature_c",
    ),
    (
        {"parameters": {"simulation.ambient.temperature_c": {"values": [-70.0, 20.0]}}},
        r"variant 0: simulation.ambient.temperature_c = -70.0\): simulation.ambient.temperature_c: "
        "Input should be greater than or equal to -40, got -70.0$",
    ),
    (
        {"parameters": {"simulation.ambient.pressure_kpa": {"min": 20.0, "max": 100.0, "n": 2}}},
        r"simulation.ambient.pressure_kpa.*\.min.*greater than or equal to 50",
    ),
]


@pytest.mark.parametrize(("change", "message"), BAD_SPECS)
def test_invalid_sweep_refused_with_the_key_named(tmp_path, short_csv, change, message):
    data = {
        "vehicle": "hev",
        "cycles": [str(short_csv)],
        "method": "grid",
        "parameters": {"battery.capacity_ah": {"values": [5.0, 7.0]}},
        **change,
    }
    with pytest.raises(SweepSpecError, match=message):
        sweep_from_dict(data, source="bad.toml")


def test_run_settings_vary_per_variant_and_key_their_runs(short_csv):
    spec = sweep_from_dict(
        {
            "vehicle": "baseline",
            "cycles": [str(short_csv)],
            "method": "grid",
            "parameters": {
                "simulation.ambient.temperature_c": {"values": [-7.0, 20.0, 35.0]},
                "body.drag_coefficient": {"values": [0.35, 0.40]},
            },
            "derived": {
                "simulation.initial_temperature_c": {"from": "simulation.ambient.temperature_c"}
            },
        },
        source="ambient.toml",
    )
    rows, tasks = runner_module.plan(spec)
    assert len(rows) == len(tasks) == 6  # every (ambient, drag) pair is its own run
    by_id = {t.run_id: t for t in tasks}
    for row in rows:
        config = by_id[row["run_id"]].config
        assert config["ambient"]["temperature_c"] == row["simulation.ambient.temperature_c"]
        assert config["initial_temperature_c"] == row["simulation.ambient.temperature_c"]
        assert (
            by_id[row["run_id"]].vehicle["body"]["drag_coefficient"] == row["body.drag_coefficient"]
        )
    assert spec.variant_config(0).ambient.temperature_c == -7.0
    assert spec.variant_vehicle(0) == spec.vehicle.with_updates({"body.drag_coefficient": 0.35})


def test_an_ambient_sweep_runs_each_setting(tmp_path, short_csv):
    spec = write_spec(
        tmp_path,
        """
vehicle = "baseline"
cycles = ["short60.csv"]
method = "grid"
[parameters]
"simulation.ambient.temperature_c" = { values = [-7.0, 35.0] }
""",
    )
    outcome = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    t = outcome.table
    assert list(t["simulation.ambient.temperature_c"]) == [-7.0, 35.0]
    assert list(t["status"]) == ["ok", "ok"] and outcome.n_executed == 2
    assert t["run_id"].nunique() == 2


def test_list_lengths_must_agree_and_nothing_runs(tmp_path, short_csv, monkeypatch):
    calls = []
    monkeypatch.setattr(runner_module, "simulate", lambda *a, **k: calls.append(a))
    spec = write_spec(
        tmp_path,
        """
vehicle = "hev"
cycles = ["short60.csv"]
method = "list"
[parameters]
"battery.capacity_ah" = { values = [4.0, 6.0] }
"isa.max_power_motoring_w" = { values = [12000.0, 15000.0, 18000.0] }
""",
    )
    out = tmp_path / "out"
    with pytest.raises(SweepSpecError, match="one length.*battery.capacity_ah: 2"):
        run_sweep(spec, out, workers=1, progress=False)
    assert not out.exists() and calls == []


# ---------------------------------------------------------------- running


def test_failing_variant_recorded_and_the_sweep_goes_on(tmp_path, short_csv):
    # a controller period that is not a whole number of 1-ms ticks fails when the run is packed
    spec = write_spec(
        tmp_path,
        """
vehicle = "baseline"
cycles = ["short60.csv"]
method = "list"
[parameters]
"rates.tcu_period_s" = { values = [0.008, 0.0085, 0.004] }
""",
    )
    outcome = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    t = outcome.table
    assert list(t["status"]) == ["ok", "failed", "ok"]
    assert "ConfigurationError" in t.loc[1, "error"] and "tcu_period_s" in t.loc[1, "error"]
    assert np.isnan(t.loc[1, "fuel_economy_km_per_l"])
    np.testing.assert_allclose(t.loc[[0, 2], "fuel_economy_km_per_l"], 7.5, rtol=0.5)
    assert np.isnan(t.loc[0, "soc_min"])  # the baseline has no battery
    assert outcome.n_failed == 1 and outcome.n_executed == 3
    # the failure is recorded, so a rerun skips it unless asked
    again = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    assert again.n_executed == 0
    retry = run_sweep(spec, tmp_path / "out", workers=1, progress=False, retry_failed=True)
    assert retry.n_executed == 1 and list(retry.table["status"]) == ["ok", "failed", "ok"]


def test_resume_keeps_finished_runs_and_runs_only_the_rest(tmp_path, short_csv, monkeypatch):
    spec = write_spec(tmp_path, HEV_SPEC.replace("soc_correction = true", "soc_correction = false"))
    out = tmp_path / "out"
    real = runner_module.simulate
    calls: list[float] = []

    def interrupted(vehicle, cycle, config):
        calls.append(vehicle.battery.capacity_ah)
        if len(calls) == 2:
            raise KeyboardInterrupt  # the user stops the sweep during its second run
        return real(vehicle, cycle, config)

    monkeypatch.setattr(runner_module, "simulate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, workers=1, progress=False)
    kept = read_results(out)
    assert len(kept) == 1 and kept.loc[0, "status"] == "ok"
    assert len(read_journal(out)) == 1

    counted: list[float] = []

    def counting(vehicle, cycle, config):
        counted.append(vehicle.battery.capacity_ah)
        return real(vehicle, cycle, config)

    monkeypatch.setattr(runner_module, "simulate", counting)
    outcome = run_sweep(spec, out, workers=1, progress=False)
    assert outcome.n_skipped == 1 and outcome.n_executed == 2 and len(counted) == 2
    assert kept.loc[0, "battery.capacity_ah"] not in counted
    t = outcome.table
    assert len(t) == 3 and (t["status"] == "ok").all()
    # the run finished before the interruption is the same row, wall time and all
    first = t[t["run_id"] == kept.loc[0, "run_id"]].iloc[0]
    assert first["wall_time_s"] == kept.loc[0, "wall_time_s"]

    counted.clear()
    again = run_sweep(spec, out, workers=1, progress=False)
    assert counted == [] and again.n_skipped == 3
    pd.testing.assert_frame_equal(again.table, t)
    # parquet and CSV agree with what run_sweep returned
    pd.testing.assert_frame_equal(read_results(out), t)
    csv = pd.read_csv(out / "results.csv", keep_default_na=False, na_values=[""])
    np.testing.assert_allclose(csv["fuel_economy_km_per_l"], t["fuel_economy_km_per_l"], rtol=1e-9)


def test_run_key_changes_with_every_input(short_csv):
    hev = hevsim.load_vehicle("hev")
    cfg = hevsim.SimulationConfig()
    cyc = hevsim.load_cycle(short_csv)
    key = run_key(hev, cyc, cfg)
    assert key == run_key(hevsim.load_vehicle("hev"), hevsim.load_cycle(short_csv), cfg)
    assert key != run_key(hev.with_updates({"battery.capacity_ah": 6.5}), cyc, cfg)
    assert key != run_key(hev, hevsim.load_cycle("hwfet"), cfg)
    assert key != run_key(hev, cyc, hevsim.SimulationConfig(soc_correction="none"))


@contextlib.contextmanager
def _port_8787_taken():
    """Hold port 8787 (Dask's default dashboard) for the block, unless someone else has it."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        try:
            sock.bind(("", 8787))
            sock.listen(1)
        except OSError:
            pass  # already taken by another program: the case this guards against
        yield
    finally:
        sock.close()


def test_local_processes_and_dask_cluster_give_the_same_table(tmp_path, short_csv):
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(write_spec(tmp_path, HEV_SPEC))
    local = run_sweep(spec, tmp_path / "local", workers=2, progress=False)
    assert (local.table["status"] == "ok").all() and len(local.table) == 3
    # spawn workers really ran them, not this process; how the three runs fall on the two
    # workers is the race of their start-up (a worker that loads its tables from the disk
    # cache may finish all three before the other has imported hevsim)
    workers = {r["worker"] for r in read_journal(tmp_path / "local").values()}
    this_process = f"{socket.gethostname()}:{os.getpid()}"
    assert 1 <= len(workers) <= 2 and this_process not in workers
    # no fixed port: the dashboards (scheduler and workers) and the scheduler take free ones,
    # so the test passes with a Dask or Jupyter dashboard on 8787 (issue 11, item 7)
    with (
        _port_8787_taken(),
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            scheduler_port=0,
            dashboard_address=":0",
            worker_dashboard_address=":0",
        ) as cluster,
    ):
        remote = run_sweep(
            spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False
        )
    assert remote.n_executed == 3
    pd.testing.assert_frame_equal(
        local.table.drop(columns=TIMING), remote.table.drop(columns=TIMING)
    )
    t = local.table
    # every standard column is there; a bigger battery and ISA recover more (raw economy)
    assert list(t.columns[:5]) == [
        "run_id",
        "variant",
        "cycle",
        "battery.capacity_ah",
        "isa.max_power_motoring_w",
    ]
    assert set(STANDARD_OUTPUTS) <= set(t.columns) and "fuel_l_per_100km" in t
    np.testing.assert_allclose(t["soc_initial"], 0.60)
    assert (t["soc_min"] <= t["soc_final"]).all() and (t["soc_final"] <= t["soc_max"]).all()
    assert np.isfinite(t["fuel_economy_corrected_km_per_l"]).all()
    np.testing.assert_allclose(t["isa.max_power_generating_w"], [14000.0, 17500.0, 21000.0])
    assert (t["audit_residual_fraction"].abs() < 1e-3).all()
    # the summary names a sweep may keep are those a corrected hybrid run produces and those
    # of the other architectures' runs
    rec = next(iter(read_journal(tmp_path / "local").values()))
    names = set(rec["summary"])
    for other in ("bev", "cx5_at", "prius", "explorer_hev", "note_epower"):
        names |= set(hevsim.simulate(other, "jp1015").summary)
    assert names == SUMMARY_KEYS
    meta = json.loads((tmp_path / "local" / "sweep.json").read_text())
    assert meta["inputs"] == list(t.columns[3:6])


# ---------------------------------------------------------------- command line and plot


def test_cli_runs_resumes_and_plots(tmp_path, short_csv):
    spec = write_spec(
        tmp_path,
        """
name = "cli"
vehicle = "baseline"
cycles = ["short60.csv"]
method = "grid"
pareto = ["fuel_economy_km_per_l:max", "speed_error_rms_km_h:min"]
[parameters]
"body.test_mass_kg" = { min = 1800.0, max = 2400.0, n = 3 }
""",
    )
    out = tmp_path / "out"
    runner = CliRunner()
    res = runner.invoke(sweep_app, [str(spec), "--out", str(out), "-w", "1", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "3 run(s) done now, 0 already done" in res.output
    t = read_results(out)
    # heavier is thirstier
    assert np.all(np.diff(t["fuel_economy_km_per_l"]) < 0)
    res = runner.invoke(sweep_app, ["run", str(spec), "--out", str(out), "--no-progress"])
    assert res.exit_code == 0 and "0 run(s) done now, 3 already done" in res.output
    res = runner.invoke(sweep_app, ["plot", str(out)])
    assert res.exit_code == 0, res.output
    png = out / "sweep.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = runner.invoke(sweep_app, ["plot", str(out), "--pareto", "nonsense,fuel_l"])
    assert res.exit_code == 2 and "nonsense" in res.output

    # mounted the way the main app mounts it: `hevsim sweep SPEC` and `hevsim sweep plot DIR`
    app = typer.Typer()
    app.command("other")(lambda: None)
    app.add_typer(sweep_app, name="sweep")
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--check"])
    assert res.exit_code == 0 and "sweep file is valid" in res.output
    res = runner.invoke(app, ["sweep", "plot", str(out), "--out", str(tmp_path / "f.png")])
    assert res.exit_code == 0 and (tmp_path / "f.png").exists()

    bad = write_spec(tmp_path, spec.read_text().replace("test_mass_kg", "test_mass_lb"))
    res = runner.invoke(sweep_app, [str(bad), "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "body.test_mass_lb" in res.output
    assert not (tmp_path / "bad").exists()


def test_journal_line_cut_short_is_ignored(tmp_path, short_csv):
    spec = write_spec(
        tmp_path,
        """
vehicle = "baseline"
cycles = ["short60.csv"]
method = "list"
[parameters]
"body.test_mass_kg" = { values = [2000.0, 2200.0] }
""",
    )
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, progress=False)
    with (out / JOURNAL).open("a") as fh:
        fh.write('{"run_id": "abc", "stat')  # a crash in the middle of a line
    again = run_sweep(spec, out, workers=1, progress=False)
    assert again.n_executed == 0 and len(again.table) == 2


# --- issue 11, item 5: huge sweeps are stated and need --yes ------------------------------------

HUGE_GRID = """
vehicle = "hev"
cycles = ["ftp75"]
[parameters]
"battery.capacity_ah" = { min = 4.0, max = 8.0, n = 1000 }
"isa.max_power_motoring_w" = { min = 10000.0, max = 20000.0, n = 1000 }
"""

HUGE_LHS = """
vehicle = "hev"
cycles = ["ftp75"]
method = "lhs"
samples = 1000000
[parameters]
"battery.capacity_ah" = { min = 4.0, max = 8.0 }
"isa.max_power_motoring_w" = { min = 10000.0, max = 20000.0 }
"""


@pytest.mark.parametrize("text", [HUGE_GRID, HUGE_LHS], ids=["grid", "lhs"])
def test_huge_sweep_is_estimated_at_once_and_needs_yes(tmp_path, text):
    import time
    import tracemalloc

    spec = write_spec(tmp_path, text)
    tracemalloc.start()
    start = time.perf_counter()
    try:
        sweep = load_sweep(spec)
        assert sweep.n_runs == 1_000_000
        last = sweep.variants[-1]
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - start < 20.0
    assert peak < 200 * 2**20  # the 1e6 variants are never all made
    if sweep.method == "grid":
        assert last == {"battery.capacity_ah": 8.0, "isa.max_power_motoring_w": 20000.0}
        assert sweep.variants[1001] == {
            "battery.capacity_ah": pytest.approx(4.004004, rel=1e-6),
            "isa.max_power_motoring_w": pytest.approx(10010.01, rel=1e-6),
        }
    runner = CliRunner()
    res = runner.invoke(sweep_app, [str(spec), "--check", "-o", str(tmp_path / "c"), "-w", "2"])
    assert res.exit_code == 0, res.output
    out = " ".join(res.stdout.split())
    assert "1000000 run(s) (3000000 simulations)" in out and "days on 2 worker(s)" in out
    assert "GB on disk" in out and "sweep file is valid" in out
    res = runner.invoke(sweep_app, [str(spec), "--out", str(tmp_path / "out"), "-w", "2"])
    assert res.exit_code == 2
    assert "--yes" in " ".join(res.stderr.split())
    assert not (tmp_path / "out").exists()


def test_lazy_variants_match_the_eager_grid():
    from hevsim.sweeps.sampling import full_grid, grid_point, grid_size

    levels = [[1, 2, 3], ["a", "b"], [0.5, 1.5, 2.5, 3.5]]
    eager = full_grid(levels)
    assert grid_size(levels) == len(eager)
    assert [grid_point(levels, i) for i in range(len(eager))] == eager


# --- issue 11, item 6: workers die with their parent; one sweep per --out -----------------------

_POOL_SCRIPT = """
import os, sys, time
from concurrent.futures import ProcessPoolExecutor
import multiprocessing
from hevsim.sweeps.runner import _init_worker

if __name__ == "__main__":
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(2, mp_context=ctx, initializer=_init_worker,
                               initargs=(os.getpid(),))
    pids = set()
    pids |= {f.result() for f in [pool.submit(os.getpid) for _ in range(8)]}
    print(" ".join(map(str, pids)), flush=True)
    time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
def test_workers_die_when_the_sweep_is_killed(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from conftest import SRC_DIR

    script = tmp_path / "pool.py"
    script.write_text(_POOL_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(SRC_DIR)}
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, env=env)
    try:
        line = proc.stdout.readline().decode()
        workers = [int(x) for x in line.split()]
        assert workers and all(_alive(p) for p in workers)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
    deadline = time.monotonic() + 15.0
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [p for p in workers if _alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, "workers outlived their killed parent"


_LOCK_SCRIPT = """
import sys, time
from hevsim.sweeps.store import folder_lock
with folder_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(600)
"""


def test_one_sweep_per_out_folder_and_a_dead_owner_releases_it(tmp_path, short_csv):
    import os
    import signal
    import subprocess
    import sys

    from conftest import SRC_DIR
    from hevsim.sweeps import SweepLocked

    out = tmp_path / "out"
    script = tmp_path / "lock.py"
    script.write_text(_LOCK_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(SRC_DIR)}
    proc = subprocess.Popen(
        [sys.executable, str(script), str(out)], stdout=subprocess.PIPE, env=env
    )
    spec = write_spec(
        tmp_path,
        f'vehicle = "baseline"\ncycles = ["{short_csv.name}"]\n'
        '[parameters]\n"body.test_mass_kg" = { values = [1800.0] }\n',
    )
    try:
        assert proc.stdout.readline().decode().strip() == "locked"
        with pytest.raises(SweepLocked, match=rf"another sweep \(.*:{proc.pid}\)"):
            run_sweep(spec, out, workers=1, progress=False)
        res = CliRunner().invoke(sweep_app, [str(spec), "--out", str(out), "-w", "1"])
        assert res.exit_code == 2 and "another sweep" in res.stderr
        assert not (out / JOURNAL).exists()
    finally:
        proc.send_signal(signal.SIGKILL)  # a dead owner: the OS releases its lock
        proc.wait()
        proc.stdout.close()
    outcome = run_sweep(spec, out, workers=1, progress=False)
    assert outcome.n_executed == 1


def test_sweep_outputs_are_0644_like_every_other_output(tmp_path, short_csv):
    """Issue 11, item 10: tables, the spec copy and the plot were written 0600."""
    import os
    import stat

    spec = write_spec(
        tmp_path,
        f'vehicle = "baseline"\ncycles = ["{short_csv.name}"]\n'
        '[parameters]\n"body.test_mass_kg" = { values = [1800.0, 1900.0] }\n',
    )
    old = os.umask(0o022)
    try:
        run_sweep(spec, tmp_path / "out", workers=1, progress=False)
        hevsim.sweeps.plot_sweep(tmp_path / "out")
    finally:
        os.umask(old)
    for name in ("results.parquet", "results.csv", "sweep.json", "sweep.toml", "sweep.png"):
        mode = stat.S_IMODE((tmp_path / "out" / name).stat().st_mode)
        assert mode == 0o644, f"{name}: {oct(mode)}"


def test_runs_side_by_side_in_threads_give_the_same_table(tmp_path, short_csv):
    """threads=2: each worker runs two variants at once with simulate_many (issue "Speed",
    item 5); the table is the one-at-a-time table except for the wall times."""
    spec = load_sweep(write_spec(tmp_path, HEV_SPEC))
    one = run_sweep(spec, tmp_path / "one", workers=1, progress=False)
    paired = run_sweep(spec, tmp_path / "paired", workers=1, threads=2, progress=False)
    assert paired.n_executed == one.n_executed == 3
    assert (paired.table["status"] == "ok").all()
    pd.testing.assert_frame_equal(one.table.drop(columns=TIMING), paired.table.drop(columns=TIMING))
    with pytest.raises(ValueError, match="threads must be >= 1"):
        run_sweep(spec, tmp_path / "bad", workers=1, threads=0, progress=False)
