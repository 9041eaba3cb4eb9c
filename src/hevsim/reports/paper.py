"""Reproduce the paper's results: runs, side-by-side tables, figures and ``report.md``.

The baseline and the hybrid run on NEDC, FTP-75, HWFET and 10-15; Tables 7, 8 and 9 are
printed beside the paper's values with the differences, and Figures 4–7, 11 and the speed
traces are written with a ``report.md`` that holds it all.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import atomic_output
from ..sim import Result, SimulationConfig, simulate
from ..vehicles import load_vehicle
from ._io import new_figure, save_figure
from .paper_values import (
    CYCLE_LABELS,
    FUEL_ECONOMY_KM_PER_L,
    IMPROVEMENT_PERCENT,
    PAPER_CYCLES,
    SOC_PERCENT,
    SPEED_ERROR_KM_H,
    SPEED_TOLERANCE_KM_H,
)

VEHICLES = ("baseline", "hev")


@dataclass
class PaperReproduction:
    """The runs of a reproduction and the files written."""

    runs: dict[tuple[str, str], Result] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    report_path: Path | None = None
    html_path: Path | None = None
    run_files: list[Path] = field(default_factory=list)
    runs_dir: Path | None = None
    #: each run scored against the dynamic-programming bound (same SOC at start and end)
    scores: dict[tuple[str, str], Any] = field(default_factory=dict)
    #: the hybrid's charge-sustaining bound per cycle
    hev_bounds: dict[str, Any] = field(default_factory=dict)

    def fe(self, vehicle: str, cycle: str, corrected: bool = False) -> float:
        """Fuel economy [km/L] of one run (SOC-corrected for the hybrid on request)."""
        s = self.runs[(vehicle, cycle)].summary
        if corrected and "fuel_economy_corrected_km_per_l" in s:
            return s["fuel_economy_corrected_km_per_l"]
        return s["fuel_economy_km_per_l"]

    def table7_rows(self) -> list[list[str]]:
        """Speed error: vehicle, cycle, allowed peak, ours rms / peak, paper rms / peak."""
        rows = []
        for (vehicle, cycle), result in self.runs.items():
            s = result.summary
            paper = SPEED_ERROR_KM_H[vehicle][cycle]
            rows.append(
                [
                    vehicle,
                    CYCLE_LABELS[cycle],
                    f"{SPEED_TOLERANCE_KM_H[cycle]:.1f}",
                    f"{s['speed_error_rms_km_h']:.2f}",
                    f"{s['speed_error_peak_km_h']:.2f}",
                    f"{paper[0]:.2f}",
                    f"{paper[1]:.2f}",
                ]
            )
        return rows

    def table8_rows(self) -> list[list[str]]:
        """HEV SOC [%]: cycle, ours max/min/final, paper max/min/final."""
        rows = []
        for cycle in PAPER_CYCLES:
            s = self.runs[("hev", cycle)].summary
            rows.append(
                [
                    CYCLE_LABELS[cycle],
                    f"{100 * s['soc_initial']:.0f}",
                    f"{100 * s['soc_max']:.1f}",
                    f"{100 * s['soc_min']:.1f}",
                    f"{100 * s['soc_final']:.1f}",
                    f"{SOC_PERCENT['max'][cycle]}",
                    f"{SOC_PERCENT['min'][cycle]}",
                    f"{SOC_PERCENT['final'][cycle]}",
                ]
            )
        return rows

    def table9_rows(self) -> list[list[str]]:
        """Fuel economy: cycle, baseline ours/paper, HEV raw/corrected/paper, improvement."""
        rows = []
        for cycle in PAPER_CYCLES:
            base = self.fe("baseline", cycle)
            hev = self.fe("hev", cycle)
            hev_c = self.fe("hev", cycle, corrected=True)
            pb = FUEL_ECONOMY_KM_PER_L["baseline"][cycle]
            ph = FUEL_ECONOMY_KM_PER_L["hev"][cycle]
            rows.append(
                [
                    CYCLE_LABELS[cycle],
                    f"{base:.2f}",
                    f"{pb:.1f}",
                    f"{100 * (base / pb - 1):+.1f} %",
                    f"{hev:.2f}",
                    f"{hev_c:.2f}",
                    f"{ph:.1f}",
                    f"{100 * (hev / ph - 1):+.1f} %",
                    f"{100 * (hev / base - 1):.1f}",
                    f"{100 * (hev_c / base - 1):.1f}",
                    f"{IMPROVEMENT_PERCENT[cycle]:.1f}",
                ]
            )
        return rows

    def bound_rows(self) -> list[list[str]]:
        """The bound: cycle, backward baseline, its forward excess, the hybrid's least fuel
        (charge-sustaining), its improvement over the backward baseline, the forward hybrid's
        distance from its bound, and the forward improvement beside it."""
        rows = []
        for cycle in PAPER_CYCLES:
            base = self.scores[("baseline", cycle)]
            hev = self.scores[("hev", cycle)]
            base_fe = base.optimal.summary["fuel_economy_km_per_l"]
            hev_fe = self.hev_bounds[cycle].summary["fuel_economy_km_per_l"]
            rows.append(
                [
                    CYCLE_LABELS[cycle],
                    f"{base_fe:.2f}",
                    f"{100 * base.excess:.1f}",
                    f"{hev_fe:.2f}",
                    f"{100 * (hev_fe / base_fe - 1):.1f}",
                    f"{100 * hev.excess:.1f}",
                    f"{100 * (self.fe('hev', cycle) / self.fe('baseline', cycle) - 1):.1f}",
                ]
            )
        return rows

    def where_rows(self) -> list[list[str]]:
        """Where the forward hybrid spends what its bound does not, per cycle: its fuel and
        the bound's (run / bound [g]) in traction and while coasting and braking, and of that,
        where the bound stopped its engine, cut its fuel or fuelled it
        (:meth:`hevsim.optimal.Score.by_phase`; at standstill both burn next to nothing)."""
        from ..controllers.optimal_kernels import MODE_FUEL_CUT, MODE_FUELLED, MODE_OFF
        from ..optimal.dp import PHASE_COAST_BRAKE, PHASE_NAMES, PHASE_TRACTION
        from ..optimal.score import coast_share_name

        keys = (
            PHASE_NAMES[PHASE_TRACTION],
            PHASE_NAMES[PHASE_COAST_BRAKE],
            *(coast_share_name(m) for m in (MODE_OFF, MODE_FUEL_CUT, MODE_FUELLED)),
        )
        rows = []
        for cycle in PAPER_CYCLES:
            shares = {s.phase: s for s in self.scores[("hev", cycle)].by_phase()}
            cells = [
                f"{_grams(shares[k].forward)} / {_grams(shares[k].bound)}" if k in shares else "-"
                for k in keys
            ]
            rows.append([CYCLE_LABELS[cycle], *cells])
        return rows


def _grams(kg: float) -> str:
    """``kg`` in grams, to the gram from 100 g up, else to a tenth (a table 80 columns wide)."""
    g = 1000.0 * kg
    return f"{g:.0f}" if abs(g) >= 100.0 else f"{g:.1f}"


WHERE_HEADER = [
    "cycle",
    "traction",
    "coast and brake",
    "of it: bound's engine stopped",
    "bound's fuel cut",
    "bound's engine fuelled",
]


BOUND_HEADER = [
    "cycle",
    "baseline backward km/L",
    "baseline forward excess %",
    "HEV bound km/L",
    "bound improv. %",
    "HEV forward from its bound %",
    "forward improv. %",
]

TABLE7_HEADER = [
    "vehicle",
    "cycle",
    "allowed peak",
    "rms ours",
    "peak ours",
    "rms paper",
    "peak paper",
]
TABLE8_HEADER = [
    "cycle",
    "initial",
    "max ours",
    "min ours",
    "final ours",
    "max paper",
    "min paper",
    "final paper",
]
TABLE9_HEADER = [
    "cycle",
    "baseline ours",
    "baseline paper",
    "diff",
    "HEV ours",
    "HEV SOC-corr.",
    "HEV paper",
    "diff",
    "improv. % ours",
    "improv. % corr.",
    "improv. % paper",
]


def _run_to_file(vehicle: str, cycle: str, config: dict | None, path: str) -> str:
    """One run in a worker process, saved as a ``.hevsim`` file; returns its path."""
    cfg = None if config is None else SimulationConfig(**config)
    return str(simulate(load_vehicle(vehicle), cycle, cfg).save(path))


def run_all(
    jobs: list[tuple[str, str]],
    runs_dir: Path,
    *,
    config: SimulationConfig | None = None,
    workers: int = 1,
    on_run: Callable[[str, str, int, int], None] | None = None,
) -> dict[tuple[str, str], tuple[Result, Path]]:
    """Simulate ``(vehicle, cycle)`` jobs and keep each as ``runs_dir/<vehicle>_<cycle>.hevsim``.

    With ``workers > 1`` the runs go to a pool of that many processes (spawned; each dies with
    this one); ``on_run(vehicle, cycle, done, total)`` is called as runs start (serial) or
    finish (pool).
    """
    runs_dir.mkdir(parents=True, exist_ok=True)
    total = len(jobs)
    paths = {job: runs_dir / f"{job[0]}_{Path(job[1]).stem}.hevsim" for job in jobs}
    out: dict[tuple[str, str], tuple[Result, Path]] = {}
    if workers <= 1 or total <= 1:
        vehicles: dict[str, object] = {}
        for index, (name, cycle) in enumerate(jobs):
            if on_run:
                on_run(name, cycle, index, total)
            vehicle = vehicles.setdefault(name, load_vehicle(name))
            result = simulate(vehicle, cycle, config)
            out[(name, cycle)] = (result, result.save(paths[(name, cycle)]))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        from ..sim.result import load_result
        from ..sweeps.runner import _init_worker

        cfg = None if config is None else config.model_dump(mode="json")
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=min(workers, total),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(os.getpid(),),
        ) as pool:
            futures = {
                pool.submit(_run_to_file, name, cycle, cfg, str(paths[(name, cycle)])): (
                    name,
                    cycle,
                )
                for name, cycle in jobs
            }
            if on_run:
                on_run(*jobs[0], 0, total)
            for done, fut in enumerate(as_completed(futures), start=1):
                job = futures[fut]
                path = Path(fut.result())
                out[job] = (load_result(path), path)
                if on_run:
                    on_run(*job, done, total)
        out = {job: out[job] for job in jobs}  # in the order asked for
    if on_run:
        on_run("done", "", total, total)
    return out


def reproduce_paper(
    out_dir: str | Path,
    *,
    config: SimulationConfig | None = None,
    on_run: Callable[[str, str, int, int], None] | None = None,
    workers: int = 1,
) -> PaperReproduction:
    """Run both vehicles on the paper's four cycles; write figures, ``report.md`` and
    ``report.html``, and keep the eight runs as ``runs/<vehicle>_<cycle>.hevsim``.

    ``on_run(vehicle, cycle, index, total)`` is called as the runs go (progress display);
    ``workers > 1`` runs them in that many processes.
    """
    from .figures import write_component_figures
    from .run_plots import plot_run

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rep = PaperReproduction()
    rep.figures += write_component_figures("hev", out_dir)
    rep.runs_dir = out_dir / "runs"
    jobs = [(name, cycle) for name in VEHICLES for cycle in PAPER_CYCLES]
    done = run_all(jobs, rep.runs_dir, config=config, workers=workers, on_run=on_run)
    for job, (result, path) in done.items():
        rep.runs[job] = result
        rep.run_files.append(path)
        rep.figures += plot_run(result, rep.runs_dir)
    score_runs(rep)
    rep.figures.append(plot_figure11(rep, out_dir / "fig11_soc.png"))
    rep.report_path = _write_report(rep, out_dir)
    rep.html_path = _write_html_report(rep, out_dir)
    return rep


def score_runs(rep: PaperReproduction) -> None:
    """Score every run against its bound, and the hybrid's charge-sustaining bound per cycle
    (about a second each on one core at a 0.001 SOC step; the kernels release the GIL, so the
    twelve go to threads)."""
    from concurrent.futures import ThreadPoolExecutor

    from ..optimal import optimal, score
    from ..optimal.score import SCORE_SETTINGS

    hev = rep.runs[("hev", PAPER_CYCLES[0])].vehicle
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        scores = {job: pool.submit(score, result) for job, result in rep.runs.items()}
        bounds = {
            cycle: pool.submit(
                optimal, hev, rep.runs[("hev", cycle)].cycle, settings=SCORE_SETTINGS
            )
            for cycle in PAPER_CYCLES
        }
        rep.scores.update({job: fut.result() for job, fut in scores.items()})
        rep.hev_bounds.update({cycle: fut.result() for cycle, fut in bounds.items()})


def plot_figure11(rep: PaperReproduction, path: Path) -> Path:
    """Figure 11: the HEV's SOC over each of the four cycles."""
    fig = new_figure(9.0, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    for cycle in PAPER_CYCLES:
        result = rep.runs[("hev", cycle)]
        ax.plot(result["time_s"], 100.0 * np.asarray(result["soc"]), label=CYCLE_LABELS[cycle])
    ax.axhline(60.0, color="0.5", lw=0.8, ls="--", label="target 60 %")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("SOC [%]")
    ax.set_ylim(45, 75)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", ncol=5, fontsize=8)
    ax.set_title("HEV state of charge over the cycles (cf. Cho & Vaughan Fig. 11)")
    return save_figure(fig, path)


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _write_report(rep: PaperReproduction, out_dir: Path) -> Path:
    parts = [
        "# hevsim: Cho & Vaughan, Part I, reproduced",
        "",
        "Vehicles `baseline.toml` and `hev.toml` (the one calibrated value, rolling resistance, "
        "was set on the baseline and carried over); 1 ms communication interval, ECU/MCU/BCU at "
        "1 kHz, TCU and SCU at 8 ms. The hybrid's supervisory strategy is ours (ECMS with an "
        "SOC-adaptive equivalence factor, idle stop, regeneration); the paper's Part II strategy "
        "is not available. SOC-corrected economy: SAE J1711-style regression of fuel on net "
        "battery energy over runs started at 55, 60 and 65 % SOC.",
        "",
        "## Table 7 — vehicle speed error [km/h]",
        "",
        _table(TABLE7_HEADER, rep.table7_rows()),
        "",
        "## Table 8 — HEV state of charge [%]",
        "",
        _table(TABLE8_HEADER, rep.table8_rows()),
        "",
        "## Table 9 — fuel economy [km/L] and improvement of the HEV [%]",
        "",
        _table(TABLE9_HEADER, rep.table9_rows()),
        "",
        "## The best possible — dynamic-programming bound on the same maps",
        "",
        "The least fuel any strategy could burn (`hevsim optimal`, README): for the baseline "
        "the backward minimum-fuel calculation, for the hybrid a dynamic program over SOC, "
        "engine mode, speed and torque split. *Forward excess* is the forward run's fuel over "
        "its bound between the same initial and final SOC.",
        "",
        _table(BOUND_HEADER, rep.bound_rows()),
        "",
        "Where the hybrid spends what its bound does not (`Score.by_phase`, run / bound [g]): "
        "per phase of each cycle's demand, and the coast and brake split by what the bound "
        "did with its engine there.",
        "",
        _table(WHERE_HEADER, rep.where_rows()),
        "",
        "## Figures",
        "",
    ]
    for path in rep.figures:
        rel = os.path.relpath(path, out_dir)
        parts.append(f"![{Path(rel).stem}]({rel})")
    parts.append("")
    path = out_dir / "report.md"
    with atomic_output(path) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    return path


def _write_html_report(rep: PaperReproduction, out_dir: Path) -> Path:
    """``report.html`` beside ``report.md``: the same tables and figures, self-contained."""
    from .html import write_html_report

    return write_html_report(
        list(rep.runs.values()),
        out_dir / "report.html",
        title="hevsim: Cho & Vaughan, Part I, reproduced",
        intro=(
            "Baseline and HEV on NEDC, FTP-75, HWFET and 10-15, beside the paper's Tables 7-9; "
            "the HEV's SOC-corrected economy is the SAE J1711-style regression over runs "
            "started at 55, 60 and 65 % SOC."
        ),
        tables=[
            ("Table 7 — vehicle speed error [km/h]", TABLE7_HEADER, rep.table7_rows()),
            ("Table 8 — HEV state of charge [%]", TABLE8_HEADER, rep.table8_rows()),
            (
                "Table 9 — fuel economy [km/L] and improvement of the HEV [%]",
                TABLE9_HEADER,
                rep.table9_rows(),
            ),
            ("The best possible — dynamic-programming bound", BOUND_HEADER, rep.bound_rows()),
            (
                "Where the HEV spends what its bound does not — run / bound [g]",
                WHERE_HEADER,
                rep.where_rows(),
            ),
        ],
        figures=[(path, Path(path).stem) for path in rep.figures],
    )
