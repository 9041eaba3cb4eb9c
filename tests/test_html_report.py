"""The self-contained HTML report: structure checked in Python, and opened in headless Chromium
to check that every figure decodes and the tables are there; ``hevsim paper`` writes it too."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest

import hevsim
from hevsim.reports import paper
from hevsim.reports.html import CSP, render_html_report, write_html_report

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
CHROMIUM = next(
    (
        p
        for p in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser"))
        if p and Path(p).exists()
    ),
    None,
)


@pytest.fixture(scope="module")
def runs(baseline_vehicle, short_cycle):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        base = hevsim.simulate(baseline_vehicle, short_cycle)
        hev = hevsim.simulate("hev", short_cycle, hevsim.SimulationConfig(soc_correction="none"))
    return base, hev


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory):
    return write_html_report(list(runs), tmp_path_factory.mktemp("html") / "report.html")


def _images(text: str) -> list[str]:
    return re.findall(r'<img [^>]*src="([^"]*)"', text)


def test_report_is_self_contained(report):
    text = report.read_text(encoding="utf-8")
    srcs = _images(text)
    assert len(srcs) == 8  # speed, engine, ratio, bsfc, soc, isa overlaid; energy, fuel
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == PNG_MAGIC
    assert f'content="{CSP}"' in text
    for forbidden in ("<script", "<link", "http://", "https://", "url("):
        assert forbidden not in text, forbidden


def test_report_holds_vehicle_cycle_summary_and_audit(report, runs):
    text = report.read_text(encoding="utf-8")
    for heading in ("Runs", "Summary", "Energy audit", "Figures", "Drive cycles", "Vehicles"):
        assert f">{heading}</h2>" in text, heading
    assert text.count("<table") == 5
    base, hev = runs
    # summary figures of both runs, and the fuel-economy difference
    assert f"{base.summary['fuel_economy_km_per_l']:.2f}" in text
    assert f"{hev.summary['fuel_economy_km_per_l']:.2f}" in text
    gain = 100 * (hev.summary["fuel_economy_km_per_l"] / base.summary["fuel_economy_km_per_l"] - 1)
    assert f"{gain:+.1f}" in text
    # audit in kJ
    assert f"{hev.audit['fuel_j'] / 1000:.2f}" in text
    assert "electric machine and inverter losses" in text
    # every vehicle parameter, with its description; those that differ are highlighted
    assert "engine.bore_mm" in text and "battery.capacity_ah" in text
    diff_rows = re.findall(r'<tr class="diff"><td>([^<]*)</td>', text)
    assert "accessory.kind" in diff_rows and "engine.bore_mm" not in diff_rows
    # the cycle and its statistics
    assert "short60" in text and "built in code by the tests" in text


def test_single_run_report(runs):
    text = render_html_report(runs[0], title="One <run>")
    assert "<h1>One &lt;run&gt;</h1>" in text
    assert len(_images(text)) == 6  # no SOC and ISA figures for the baseline
    with pytest.raises(ValueError, match="no results"):
        render_html_report([])


def _chromium(*args: str, tmp: Path) -> subprocess.CompletedProcess:
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--no-first-run",
        "--disable-sync",
        "--host-resolver-rules=MAP * ~NOTFOUND",  # any network fetch would fail
        f"--user-data-dir={tmp / 'profile'}",
        *args,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90, check=False)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")
def test_report_opens_in_chromium_with_every_figure(report, tmp_path):
    text = report.read_text(encoding="utf-8")
    n_img = len(_images(text))
    # a probe script (the report itself has none) counts the decoded images on load
    probe = text.replace(CSP, CSP + "; script-src 'unsafe-inline'").replace(
        "</body>",
        "<script>window.addEventListener('load', function () {"
        "var ok = 0; for (var i = 0; i < document.images.length; i++) {"
        "var im = document.images[i]; if (im.complete && im.naturalWidth > 0) ok++; }"
        "document.body.setAttribute('data-images', document.images.length);"
        "document.body.setAttribute('data-decoded', ok);"
        "document.body.setAttribute('data-tables', document.querySelectorAll('table').length);"
        "});</script></body>",
    )
    page = tmp_path / "probe.html"
    page.write_text(probe, encoding="utf-8")
    done = _chromium("--virtual-time-budget=10000", "--dump-dom", page.as_uri(), tmp=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    body = re.search(r"<body[^>]*>", done.stdout)
    assert body, done.stdout[:500]
    attrs = dict(re.findall(r'data-(\w+)="(\d+)"', body.group(0)))
    assert attrs == {"images": str(n_img), "decoded": str(n_img), "tables": "5"}
    assert "fuel economy" in done.stdout and "Energy audit" in done.stdout

    # and the report itself, unchanged, renders to a screenshot that is not blank
    shot = tmp_path / "shot.png"
    done = _chromium(
        "--window-size=1200,1600", f"--screenshot={shot}", report.as_uri(), tmp=tmp_path
    )
    assert done.returncode == 0 and shot.exists(), done.stderr[-2000:]
    from matplotlib.image import imread

    img = imread(shot)
    assert img.shape[:2] == (1600, 1200)
    assert float(img[..., :3].std()) > 0.05


def test_paper_writes_report_html_beside_report_md(runs, tmp_path, monkeypatch):
    base, hev = runs
    # stand-ins for the eight full-cycle runs and their figures, to keep this test short
    monkeypatch.setattr(paper, "simulate", lambda v, c, cfg=None: hev if v.is_hybrid else base)
    monkeypatch.setattr("hevsim.reports.figures.write_component_figures", lambda *a, **k: [])
    monkeypatch.setattr("hevsim.reports.run_plots.plot_run", lambda *a, **k: [])
    rep = paper.reproduce_paper(tmp_path)
    assert rep.report_path == tmp_path / "report.md"
    assert rep.html_path == tmp_path / "report.html"
    text = rep.html_path.read_text(encoding="utf-8")
    for title in ("Table 7", "Table 8", "Table 9", "Summary", "Energy audit", "Vehicles"):
        assert title in text, title
    # where the hybrid spends what its bound does not, in both reports (Score.by_phase)
    assert "Where the HEV spends what its bound does not" in text
    md = rep.report_path.read_text(encoding="utf-8")
    assert "| cycle | traction | coast and brake | of it: bound's engine stopped |" in md
    assert len(_images(text)) == len(rep.figures) == 1  # Fig. 11, embedded
    assert "<script" not in text
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fig11_soc.png",
        "report.html",
        "report.md",
        "runs",
    ]
    # issue 11, item 12: the eight runs are kept, for `hevsim plot` and `hevsim report`
    assert rep.runs_dir == tmp_path / "runs"
    assert sorted(p.name for p in rep.run_files) == sorted(
        f"{v}_{c}.hevsim" for v in ("baseline", "hev") for c in ("ftp75", "hwfet", "jp1015", "nedc")
    )
    assert all(p.parent == rep.runs_dir and p.is_file() for p in rep.run_files)
    assert hevsim.load_result(rep.run_files[0]).summary == base.summary


def test_runs_on_different_cycles_are_not_compared(runs, baseline_vehicle):
    """Issue 11, item 2: an 'improvement' only between runs on the same cycle."""
    from hevsim.reports.compare import comparison_references, unpaired_note

    base, hev = runs
    standstill = hevsim.DriveCycle([0.0, 30.0], [0.0, 0.0], name="parked30")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        other = hevsim.simulate("hev", standstill, hevsim.SimulationConfig(soc_correction="none"))
    assert comparison_references([base, other]) == [None, None]
    assert comparison_references([base, other, hev]) == [None, None, 0]
    text = render_html_report([base, other])
    assert "vs baseline" not in text
    assert "no comparison for" in text and "same cycle" in text
    both = render_html_report([base, other, hev])
    assert "vs baseline, short60" in both
    assert unpaired_note([base, hev], ["b", "h"]) is None


def test_plot_fuel_of_runs_on_different_cycles_says_so(runs, tmp_path):
    """Issue 11, item 2: ``hevsim plot`` of runs on two cycles names the runs left unpaired."""
    from typer.testing import CliRunner

    from hevsim import cli

    base, _ = runs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        other = hevsim.simulate(
            "baseline", hevsim.DriveCycle([0.0, 30.0], [0.0, 0.0], name="parked30")
        )
    files = [str(base.save(tmp_path / "b.hevsim")), str(other.save(tmp_path / "o.hevsim"))]
    out = tmp_path / "fuel.png"
    res = CliRunner().invoke(cli.app, ["plot", *files, "--kind", "fuel", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "no comparison for" in " ".join(res.stderr.split())
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_paper_runs_go_to_a_process_pool(tmp_path):
    """Issue 11, item 12: ``--workers N`` runs the simulations in N processes."""
    cycle = tmp_path / "c20.csv"
    cycle.write_text("time_s,speed_km_h\n0,0\n5,20\n15,20\n20,0\n", encoding="utf-8")
    seen = []
    jobs = [("baseline", str(cycle)), ("hev", str(cycle))]
    done = paper.run_all(
        jobs,
        tmp_path / "runs",
        config=hevsim.SimulationConfig(soc_correction="none", on_trace_miss="ignore"),
        workers=2,
        on_run=lambda v, c, i, n: seen.append((v, i, n)),
    )
    assert list(done) == jobs
    assert seen[-1] == ("done", 2, 2)
    for (vehicle, _), (result, path) in done.items():
        assert (
            result.vehicle.name == vehicle and path == tmp_path / "runs" / f"{vehicle}_c20.hevsim"
        )
        assert result.meta["file"] == str(path)  # it came back from a worker through its file


def test_paper_names_report_html_and_the_runs(tmp_path, monkeypatch):
    """Issue 11, item 12: the closing line names report.html and the run folder; Table 9 is
    whole at 80 columns."""
    from rich.console import Console
    from typer.testing import CliRunner

    from hevsim import cli

    class Rep:
        report_path = tmp_path / "report.md"
        html_path = tmp_path / "report.html"
        figures = [tmp_path / "a.png"] * 42
        runs_dir = tmp_path / "runs"
        run_files = [tmp_path / "runs" / f"r{i}.hevsim" for i in range(8)]

        def table7_rows(self):
            return [["baseline", "FTP-75", "3.2", "0.43", "1.87", "0.49", "2.32"]]

        def table8_rows(self):
            return [["FTP-75", "60", "61.0", "56.0", "59.0", "65", "52", "60"]]

        def table9_rows(self):
            return [
                [
                    "FTP-75",
                    "10.08",
                    "10.0",
                    "+0.8 %",
                    "10.96",
                    "11.02",
                    "11.4",
                    "-3.9 %",
                    "14.0",
                    "13.5",
                    "16.3",
                ]
            ]

    calls = {}

    def fake(out, on_run=None, workers=1):
        calls["workers"] = workers
        return Rep()

    monkeypatch.setattr(paper, "reproduce_paper", fake)
    monkeypatch.setattr(cli, "console", Console(width=80))
    res = CliRunner().invoke(cli.app, ["paper", "--out", str(tmp_path), "--workers", "2"])
    assert res.exit_code == 0, res.output
    assert calls["workers"] == 2
    flat = "".join(res.stdout.split())
    assert "report.html" in flat and "8runs" in flat and str(tmp_path / "runs") in flat
    assert "…" not in res.stdout
    assert max(len(line) for line in res.stdout.splitlines()[:-6]) <= 80
    for value in ("10.08", "10.96", "11.02", "+0.8 %", "-3.9 %", "14.0", "13.5", "16.3"):
        assert value in res.stdout
