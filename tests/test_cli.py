"""The ``hevsim`` command line: every command once, its files, and its errors (exit code 2 with a
message, never a traceback)."""

from __future__ import annotations

import csv
import importlib.util
import json
import re

import pytest
from rich.console import Console
from typer.testing import CliRunner

from hevsim import cli
from hevsim.cycles import BUILTIN_CYCLES
from hevsim.sim.result import CHANNELS

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _has_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


@pytest.fixture(autouse=True)
def wide_consoles(monkeypatch):
    """Rich wraps tables to 80 columns when not on a terminal; widen it so names stay whole."""
    monkeypatch.setattr(cli, "console", Console(width=250))
    monkeypatch.setattr(cli, "err_console", Console(width=250, stderr=True))


@pytest.fixture()
def runner() -> CliRunner:
    return CliRunner()


def invoke(runner: CliRunner, *args: str):
    return runner.invoke(cli.app, list(args))


def assert_clean_failure(result, *fragments: str) -> None:
    """Exit code 2, the message on stderr, no traceback."""
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)
    assert "error:" in result.stderr
    assert "Traceback" not in result.output
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


def _png_ok(path) -> bool:
    return path.is_file() and path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 5000


# ---------------------------------------------------------------------------------------------
# cycles


def test_cycles_lists_every_builtin(runner):
    result = invoke(runner, "cycles")
    assert result.exit_code == 0, result.output
    assert "Built-in drive cycles" in result.stdout
    rows = {line.split("│")[1].strip() for line in result.stdout.splitlines() if "│" in line}
    assert set(BUILTIN_CYCLES) <= rows
    # statistics of one row: FTP-75 lasts 1874 s and covers 17.77 km
    ftp = next(line for line in result.stdout.splitlines() if "│ ftp75 " in line)
    assert "1874" in ftp and "17.77" in ftp


def test_cycles_show_writes_png(runner, tmp_path):
    png = tmp_path / "figs" / "f.png"
    result = invoke(runner, "cycles", "show", "nedc", "--plot", str(png))
    assert result.exit_code == 0, result.output
    assert _png_ok(png)
    assert "wrote" in result.stdout
    assert "duration_s" in result.stdout and "1180" in result.stdout


def test_cycles_show_says_what_the_ambient_columns_give_and_their_key(runner, tmp_path):
    route = tmp_path / "route.csv"
    route.write_text(
        "time_s,speed_km_h,distance_km,temperature_c,pressure_kpa\n"
        "0,0,3.0,10,100\n1,36,3.01,12,95\n2,36,3.02,9,90\n"
    )
    result = invoke(runner, "cycles", "show", str(route))
    assert result.exit_code == 0, result.output
    assert (
        "ambient: temperature 9 to 12 °C, pressure 90 to 100 kPa, along the distance driven "
        "(0 to 0.02 km); it overrides the run's ambient"
    ) in " ".join(result.stdout.split())
    timed = tmp_path / "timed.csv"
    timed.write_text("time_s,speed_km_h,temperature_c\n0,0,30\n1,5,31\n")
    result = invoke(runner, "cycles", "show", str(timed))
    assert "ambient: temperature 30 to 31 °C, along time" in result.stdout
    assert "ambient" not in invoke(runner, "cycles", "show", "nedc").stdout


def test_cycles_show_unknown(runner):
    result = invoke(runner, "cycles", "show", "nosuch_cycle")
    assert_clean_failure(result, "nosuch_cycle")


# ---------------------------------------------------------------------------------------------
# size


def _quantity(stdout: str, label: str) -> str:
    line = next(line for line in stdout.splitlines() if label in line)
    return line.split("│")[2].strip()


def test_size_applies_paper_rules(runner):
    result = invoke(runner, "size", "--curb-mass", "1594", "--gross-mass", "2200")
    assert result.exit_code == 0, result.output
    out = result.stdout
    power_kw = float(re.match(r"([\d.]+) kW", _quantity(out, "engine peak power")).group(1))
    assert power_kw == pytest.approx(149.0, abs=0.6)  # 93.2 kW/t x 1.594 t = 148.6 kW
    litres = float(re.match(r"([\d.]+) L", _quantity(out, "engine displacement")).group(1))
    assert litres == pytest.approx(3.3, abs=0.05)  # 148.6 / 45.4 = 3.27 L
    isa_kw = float(re.match(r"([\d.]+) kW", _quantity(out, "ISA power")).group(1))
    assert isa_kw == pytest.approx(15.0, abs=0.05)
    assert "15.0 / 17.5 kW" in _quantity(out, "ISA motoring / generating")
    assert "170" in _quantity(out, "ISA torque")


def test_size_scales_with_mass(runner):
    result = invoke(runner, "size", "--curb-mass", "1000", "--gross-mass", "1500")
    assert result.exit_code == 0, result.output
    power = _quantity(result.stdout, "engine peak power")
    assert power == "93.2 kW"


def test_size_refuses_bad_mass(runner):
    result = invoke(runner, "size", "--curb-mass", "-1")
    assert_clean_failure(result)


# ---------------------------------------------------------------------------------------------
# run


def test_run_prints_summary_and_writes_csv(runner, tmp_path):
    out = tmp_path / "x.csv"
    result = invoke(runner, "run", "--vehicle", "baseline", "--cycle", "jp1015", "--out", str(out))
    assert result.exit_code == 0, result.output
    stdout = result.stdout
    assert "baseline on jp1015" in stdout
    for label in ("fuel economy", "distance", "speed error rms", "audit residual"):
        assert label in stdout
    fe = float(_quantity(stdout, "fuel economy "))
    assert 3.0 < fe < 30.0  # km/L: a plausible number, not a calibration check
    assert "km/L" in stdout
    assert f"wrote {out}" in stdout.replace("\n", "")
    with out.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))
    assert rows[0] == [c.name for c in CHANNELS if c.name in rows[0]]
    assert {"time_s", "engine_speed_rad_s", "fuel_rate_kg_s"} <= set(rows[0])
    assert len(rows) - 1 == round(660 / 0.1) + 1
    assert "warning" not in result.stderr


def test_run_json_is_parseable(runner):
    result = invoke(runner, "run", "--cycle", "jp1015", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert set(data) >= {"summary", "audit"}
    s = data["summary"]
    assert s["duration_s"] == pytest.approx(660.0)
    assert s["fuel_kg"] > 0.0 and s["distance_km"] == pytest.approx(4.165, rel=0.01)
    assert abs(s["audit_residual_fraction"]) < 1e-3
    assert data["audit"]["fuel_j"] > 0.0


def test_run_unknown_cycle(runner):
    result = invoke(runner, "run", "--cycle", "nosuch_cycle")
    assert_clean_failure(result, "nosuch_cycle", "unknown drive cycle")
    assert result.stdout == ""


def test_run_unknown_vehicle(runner):
    result = invoke(runner, "run", "--vehicle", "concorde", "--cycle", "jp1015")
    assert_clean_failure(result, "concorde")


def test_run_rate_mismatch(runner):
    result = invoke(runner, "run", "--cycle", "jp1015", "--dt", "0.003")
    assert_clean_failure(result, "rates.driver_period_s")


def test_run_bad_solver(runner):
    result = invoke(runner, "run", "--cycle", "jp1015", "--solver", "euler")
    assert_clean_failure(result, "solver")


@pytest.mark.parametrize(
    ("option", "value", "field"),
    [
        ("--ambient-temperature", "-70", "--ambient-temperature (ambient.temperature_c)"),
        ("--ambient-pressure", "20", "--ambient-pressure (ambient.pressure_kpa)"),
        ("--initial-temperature", "99", "--initial-temperature (initial_temperature_c)"),
    ],
)
def test_run_refuses_temperatures_out_of_range(runner, option, value, field):
    result = invoke(runner, "run", "--cycle", "jp1015", option, value)
    assert_clean_failure(result, field)


def test_run_temperature_options_reach_the_config():
    config = cli._config_from_options(
        {"initial_temperature_c": -7.0, "ambient": {"temperature_c": -7.0}}
    )
    assert config.initial_temperature_c == -7.0
    assert config.ambient.temperature_c == -7.0
    assert config.ambient.pressure_kpa == 101.325  # the default, not dropped


def test_run_reports_trace_miss_as_warning(runner, tmp_path):
    cycle = tmp_path / "launch.csv"
    cycle.write_text("time_s,speed_km_h\n0,0\n1,0\n6,150\n10,150\n", encoding="utf-8")
    result = invoke(runner, "run", "--cycle", str(cycle), "--json")
    assert result.exit_code == 0, result.output
    assert "warning:" in result.stderr and "could not follow" in result.stderr
    assert json.loads(result.stdout)["summary"]["trace_miss_time_s"] > 4.0


# ---------------------------------------------------------------------------------------------
# wired by the lead: test only when present


@pytest.mark.skipif(not _has_module("hevsim.reports.figures"), reason="maps not wired yet")
def test_maps_writes_component_figures(runner, tmp_path):
    result = invoke(runner, "maps", "--out", str(tmp_path), "--vehicle", "baseline")
    assert result.exit_code == 0, result.output
    pngs = sorted(tmp_path.glob("*.png"))
    assert len(pngs) >= 4
    assert all(_png_ok(p) for p in pngs)
    assert result.stdout.count("wrote") == len(pngs)


@pytest.mark.skipif(not _has_module("hevsim.reports.run_plots"), reason="run --plot not wired yet")
def test_run_plot_writes_figures(runner, tmp_path):
    result = invoke(runner, "run", "--cycle", "jp1015", "--plot", str(tmp_path / "plots"))
    assert result.exit_code == 0, result.output
    pngs = sorted((tmp_path / "plots").glob("*.png"))
    assert pngs and all(_png_ok(p) for p in pngs)
    assert all(p.name.startswith("baseline_jp1015") for p in pngs)
    # beside the run's figures, where it spends what the bound does not
    assert "baseline_jp1015_score.png" in [p.name for p in pngs]


# ---------------------------------------------------------------------------------------------
# issue 11: nothing silent, nothing lost

LOGGED_CSV = "time_s,speed_km_h\n1000,0\n1010,40\n1050,40\n1060,0\n"


def test_late_start_cycle_is_shown_and_run_shifted(runner, tmp_path):
    """Item 1: logged time from 1000 s is shifted to 0 s, said so, and the run drives it."""
    cycle = tmp_path / "logged.csv"
    cycle.write_text(LOGGED_CSV, encoding="utf-8")
    shown = invoke(runner, "cycles", "show", str(cycle))
    assert shown.exit_code == 0, shown.output
    assert "note:" in shown.stdout and "shifted" in shown.stdout
    assert "warning:" in shown.stderr and "starts at 1000 s" in shown.stderr
    ran = invoke(runner, "run", "--cycle", str(cycle), "--json")
    assert ran.exit_code == 0, ran.output
    s = json.loads(ran.stdout)["summary"]
    assert s["duration_s"] == pytest.approx(60.0)
    assert s["distance_km"] == pytest.approx(0.5556, rel=0.02)  # not a parked car
    assert "starts at 1000 s" in ran.stderr


@pytest.fixture()
def read_only(tmp_path, monkeypatch):
    """A folder that refuses new files as a read-only one does (the tests may run as root,
    whom chmod does not stop): creating a file in it raises EACCES naming the temporary file."""
    import os
    import tempfile

    ro = tmp_path / "ro"
    real = tempfile.mkstemp

    def mkstemp(suffix=None, prefix=None, dir=None, text=False):
        if dir is not None and str(dir).startswith(str(ro)):
            name = os.path.join(dir, f"{prefix or 'tmp'}x1y2z3{suffix or ''}")
            raise PermissionError(13, "Permission denied", name)
        return real(suffix=suffix, prefix=prefix, dir=dir, text=text)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    return ro


def _sweep_spec(tmp_path):
    cycle = tmp_path / "c10.csv"
    cycle.write_text("time_s,speed_km_h\n0,0\n10,0\n", encoding="utf-8")
    spec = tmp_path / "s.toml"
    spec.write_text(
        f'vehicle = "baseline"\ncycles = ["{cycle.name}"]\n'
        '[parameters]\n"body.test_mass_kg" = { values = [1800.0] }\n',
        encoding="utf-8",
    )
    return spec


@pytest.mark.parametrize(
    ("args", "target"),
    [
        (["maps", "--out", "{ro}/maps", "--vehicle", "baseline"], "{ro}/maps/"),
        (["cycles", "show", "nedc", "--plot", "{ro}/nedc.png"], "{ro}/nedc.png"),
        (["run", "--cycle", "{cycle}", "--plot", "{ro}/plots"], "{ro}/plots/"),
        (["paper", "--out", "{ro}/paper"], "{ro}/paper/"),
        (["sweep", "{spec}", "--out", "{ro}/sweep", "-w", "1"], "{ro}/sweep/"),
    ],
    ids=["maps", "cycles-show-plot", "run-plot", "paper", "sweep"],
)
def test_read_only_output_is_one_clear_line(runner, tmp_path, read_only, args, target):
    """Item 8: a read-only --out/--plot gets one line naming the target, not a traceback."""
    spec = _sweep_spec(tmp_path)
    cycle = tmp_path / "short.csv"
    cycle.write_text("time_s,speed_km_h\n0,0\n5,20\n10,0\n", encoding="utf-8")
    fill = {"ro": str(read_only), "cycle": str(cycle), "spec": str(spec)}
    result = invoke(runner, *[a.format(**fill) for a in args])
    assert_clean_failure(result, "cannot write: Permission denied", target.format(**fill))
    assert "x1y2z3" not in result.stderr and ".tmp" not in result.stderr


def test_sweep_on_a_full_disk_is_one_clear_line(runner, tmp_path, monkeypatch):
    """Item 8: a sweep when the disk fills says so, naming the file, not a traceback."""
    import errno

    from hevsim.sweeps import store

    def fsync(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.os, "fsync", fsync)
    out = tmp_path / "sweep"
    result = invoke(runner, "sweep", str(_sweep_spec(tmp_path)), "--out", str(out), "-w", "1")
    assert_clean_failure(result, "No space left on device (the disk is full)", str(out))
    assert ".tmp" not in result.stderr


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--dt", "0"], ["--dt (communication_interval_s)", "greater than 0", "got 0.0"]),
        (["--log-interval", "0"], ["--log-interval (log_interval_s)", "greater than 0"]),
        (
            ["--solver", "euler"],
            ["--solver (solver)", "'adaptive', 'rk4' or 'heun'", "got 'euler'"],
        ),
        (["--log-interval", "1e-6"], ["log_interval_s = 1e-06 s is shorter", "0.001 s"]),
    ],
    ids=["dt0", "log0", "euler", "log1us"],
)
def test_bad_run_options_are_one_plain_line(runner, args, fragments):
    """Item 9: no pydantic dump, no URL; a too-fine log interval is refused, not clamped."""
    result = invoke(runner, "run", "--cycle", "jp1015", *args)
    assert_clean_failure(result, *fragments)
    assert "pydantic" not in result.stderr and "http" not in result.stderr
    assert "validation error" not in result.stderr


def test_first_run_compile_check(tmp_path):
    """Item 11: compiling is expected without a compiled signature and without a cache index."""
    from hevsim.sim.jitcache import kernels_need_compiling

    class Kernel:
        __name__ = "run_kernel"
        signatures: list = []

    assert kernels_need_compiling(Kernel(), tmp_path)
    (tmp_path / "core_abc").mkdir()
    (tmp_path / "core_abc" / "kernel.run_kernel-123.py311.nbi").write_bytes(b"")
    assert not kernels_need_compiling(Kernel(), tmp_path)
    compiled = Kernel()
    compiled.signatures = ["(float64,)"]
    assert not kernels_need_compiling(compiled, tmp_path / "empty")
    assert not kernels_need_compiling(lambda: None, tmp_path / "empty")  # NUMBA_DISABLE_JIT


def test_first_run_says_it_compiles(runner, monkeypatch):
    """Item 11: 'hevsim run' says so on stderr before a run that compiles; stdout stays clean."""
    from hevsim.sim import jitcache

    monkeypatch.setattr(jitcache, "kernels_need_compiling", lambda **_: True)
    result = invoke(runner, "run", "--cycle", "jp1015", "--json")
    assert result.exit_code == 0, result.output
    assert "compiling the simulation kernels (first run only" in result.stderr
    json.loads(result.stdout)
    monkeypatch.setattr(jitcache, "kernels_need_compiling", lambda **_: False)
    result = invoke(runner, "run", "--cycle", "jp1015", "--json")
    assert "compiling" not in result.stderr


def test_version(runner):
    """Item 14: hevsim --version."""
    import hevsim

    result = invoke(runner, "--version")
    assert result.exit_code == 0 and result.stdout.strip() == f"hevsim {hevsim.__version__}"


def test_run_speed_unit_for_a_bare_speed_column(runner, tmp_path):
    """Item 14: the option the CSV error message asks for exists."""
    cycle = tmp_path / "bare.csv"
    cycle.write_text("time_s,speed\n0,0\n5,20\n10,0\n", encoding="utf-8")
    result = invoke(runner, "run", "--cycle", str(cycle), "--json")
    assert_clean_failure(result, "speed_unit")
    result = invoke(runner, "run", "--cycle", str(cycle), "--speed-unit", "km/h", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["summary"]["distance_km"] == pytest.approx(
        20 / 3.6 * 5 / 1000, rel=0.05
    )


def test_run_json_is_the_only_stdout_and_carries_warnings_and_strict(runner, tmp_path):
    """Item 14: with --json and --out, stdout is JSON alone (for `| jq`), warnings are in it,
    and --strict exits 1 on a missed trace."""
    cycle = tmp_path / "launch.csv"
    cycle.write_text("time_s,speed_km_h\n0,0\n1,0\n6,150\n10,150\n", encoding="utf-8")
    out = tmp_path / "x.csv"
    result = invoke(runner, "run", "--cycle", str(cycle), "--json", "--out", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)  # nothing else on stdout
    assert any("could not follow" in w for w in data["warnings"]) and data["trace_missed"]
    assert f"wrote {out}" in result.stderr.replace("\n", "")
    strict = invoke(runner, "run", "--cycle", str(cycle), "--json", "--strict")
    assert strict.exit_code == 1
    json.loads(strict.stdout)
    assert "missed the speed trace" in strict.stderr
    ok = invoke(runner, "run", "--cycle", "jp1015", "--strict")
    assert ok.exit_code == 0, ok.output


def test_run_prints_total_wall_time_and_its_parts(runner):
    """Item 15: the hybrid's SOC correction adds two runs; the total and its parts are shown."""
    result = invoke(runner, "run", "-v", "hev", "-c", "jp1015")
    assert result.exit_code == 0, result.output
    m = re.search(
        r"wall time ([\d.]+) s in all: main run ([\d.]+) s, 2 SOC-correction runs ([\d.]+) s "
        r"beside it \(threads: ([\d.]+) s for the three\), "
        r"loading, packing and the rest ([\d.]+) s",
        " ".join(result.stdout.split()),
    )
    assert m, result.stdout
    total, main, soc, kernels, rest = map(float, m.groups())
    # the correction runs go beside the main run, in threads: the three take `kernels`
    assert soc > 0 and main > 0 and kernels >= main
    assert total == pytest.approx(kernels + rest, abs=0.02)
    data = json.loads(invoke(runner, "run", "-v", "hev", "-c", "jp1015", "--json").stdout)
    t = data["wall_time_s"]
    assert set(t) == {"total", "main_run", "soc_correction_runs", "kernels", "other"}
    assert t["total"] >= t["kernels"] >= t["main_run"]


def test_compile_compiles_the_named_variants_and_says_where(runner):
    out = runner.invoke(cli.app, ["compile", "--vehicle", "bev"])
    assert out.exit_code == 0, out.output
    assert re.search(r"^bev: \d+\.\d s$", out.output, re.M)
    assert "p1_ivt" not in out.output  # only the vehicle asked for
    assert "kernels cached in" in out.output


def test_compile_names_an_unknown_vehicle(runner):
    out = runner.invoke(cli.app, ["compile", "--vehicle", "no_such_car"])
    assert out.exit_code == 2
    assert "no_such_car" in out.output


def test_run_scores_against_the_bound(runner):
    result = invoke(runner, "run", "--cycle", "jp1015", "--json")
    assert result.exit_code == 0, result.output
    score = json.loads(result.stdout)["score"]
    assert score["quantity"] == "fuel_kg"
    assert 0.0 < score["bound"] < score["forward"]
    assert score["forward_excess"] == pytest.approx(score["forward"] / score["bound"] - 1.0)
    table = invoke(runner, "run", "--cycle", "jp1015")
    assert re.search(r"within \d+\.\d % of optimal", table.stdout)
    assert "of optimal" not in invoke(runner, "run", "--cycle", "jp1015", "--no-score").stdout
    assert score["caveat"] == ""  # a hot run at the default ambient: the bound's own conditions
    phases = {share["phase"]: share for share in score["by_phase"]}
    main = [phases[name] for name in ("standstill", "traction", "coast and brake")]
    assert sum(share["forward"] for share in main) == pytest.approx(score["forward"], rel=1e-6)
    assert sum(share["bound"] for share in main) == pytest.approx(score["bound"], rel=1e-9)
    assert re.search(r"traction \(\d+ s\) +│ +\d+\.\d / \d+\.\d │ g, run / bound", table.stdout)


def test_thermal_caveat_names_what_the_bound_does_not_see():
    from hevsim.optimal.score import thermal_caveat
    from hevsim.sim import SimulationConfig

    assert thermal_caveat(SimulationConfig()) == ""
    cold = thermal_caveat(
        SimulationConfig(initial_temperature_c=-7.0, ambient={"temperature_c": -7.0})
    )
    assert "started cold at -7 °C" in cold and "ambient -7 °C" in cold


def test_optimal_prints_writes_and_refuses(runner, tmp_path):
    png = tmp_path / "dp.png"
    out = tmp_path / "dp.csv"
    result = invoke(runner, "optimal", "hev", "jp1015", "--plot", str(png), "--out", str(out))
    assert result.exit_code == 0, result.output
    assert "fuel, least possible" in result.stdout
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert out.stat().st_size > 1000
    data = json.loads(invoke(runner, "optimal", "baseline", "jp1015", "--json").stdout)
    assert data["architecture"] == "conventional_ivt" and data["fuel_kg"] > 0.0
    bad = invoke(runner, "optimal", "hev", "jp1015", "--final-soc", "0.99")
    assert bad.exit_code == 2 and "final_soc" in bad.stderr
    bad = invoke(runner, "optimal", "hev", "jp1015", "--soc-step", "0")
    assert bad.exit_code == 2 and "--soc-step" in bad.stderr


def test_new_commands_name_an_unwritable_output_in_one_line(runner):
    """hevsim optimal and hevsim perf: a path through a file is refused with its name, one
    line and exit 2 (perf before its runs), never a traceback."""
    bad = invoke(runner, "optimal", "baseline", "jp1015", "--out", "/dev/null/bound.csv")
    assert_clean_failure(bad, "/dev/null/bound.csv: cannot write", "not a folder")
    bad = invoke(runner, "perf", "baseline", "--tests", "top_speed", "--plot", "/dev/null/p.png")
    assert_clean_failure(bad, "/dev/null/p.png: cannot write", "not a folder")
    assert "wall time" not in bad.stdout  # refused before the runs
