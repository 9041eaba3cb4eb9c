"""The calibrated vehicle file: the original text with each fitted value replaced in place and
commented with its fit (value, bounds, standard error), the data and the residuals."""

from __future__ import annotations

import csv
import datetime
import io
import re
from pathlib import Path

from ..fileio import atomic_output
from ..vehicles import load_vehicle
from ..vehicles.model import table_span, vehicle_text


def _pct(x: float) -> str:
    return f"{100.0 * x:+.2f} %"


def fit_comment(result, value) -> list[str]:
    """Comment lines for one fitted value."""
    at = " (AT A BOUND: widen it or fit fewer parameters)" if value.at_bound else ""
    lines = [
        f"# calibrated: {value.value:.6g} +- {value.std_error:.2g} (1 sigma, from the Jacobian)"
        f", bounds [{value.low:g}, {value.high:g}], start {value.start:g}{at}",
        f"#   by hevsim calibrate ({_method(result)}) against {result.data_source}",
    ]
    return lines


def _method(result) -> str:
    if result.method == "pymoo":
        return "pymoo NSGA-II, the Pareto compromise"
    n = len(result.search.get("starts", ())) or 1
    return "least squares" + (f", best of {n} starts" if n > 1 else "")


def _search_lines(result) -> list[str]:
    """How the values were found: the least-squares call, its starts, or pymoo's search."""
    if result.method == "pymoo":
        s = result.search
        files = ", ".join(p.name for p in result.pareto_files) or "not written"
        return [
            f"# fitted to {result.data_source} (pymoo NSGA-II over the normalised parameters,"
            f" population {s['population']}, {s['generations']} generations, seed {s['seed']};"
            f" {result.n_simulations} simulations).",
            f"# objectives (rms scaled residual of each): {' | '.join(s['objectives'])};"
            f" {int(s['front'].sum())} Pareto points ({files}); the value below is the",
            "# compromise: the Pareto point nearest the ideal after normalising each objective"
            " over the front.",
        ]
    lines = [
        f"# fitted to {result.data_source} (scipy least_squares, bounded, scaled residuals;"
        f" {result.n_simulations} simulations)."
    ]
    if result.search.get("starts"):
        s = result.search
        costs = ", ".join(f"{c:.3g}" for _, _, c in s["starts"])
        lines.append(
            f"# {len(s['starts'])} starts (the vehicle's values, then scrambled Sobol, seed"
            f" {s['seed']}), sums of squares {costs}: kept start {s['best_start'] + 1}."
        )
    return lines


def summary_comment(result) -> list[str]:
    """Header lines: data, fitted names, residuals before and after, held-out check."""
    names = ", ".join(v.path for v in result.fitted)
    lines = [
        f"# Calibrated by `hevsim calibrate` on {datetime.date.today().isoformat()}: {names}",
        *_search_lines(result),
        f"# fit residual rms {result.rms_before:.3g} -> {result.rms_after:.3g} (scaled);"
        f" held out {result.holdout_rms_before:.3g} -> {result.holdout_rms_after:.3g}",
    ]
    for row in result.rows:
        if row["unit"] in ("kg/s", "-", "rad/s"):
            lines.append(
                f"#   {row['label']} ({row['part']}): rms error {row['error_before']:.4g} -> "
                f"{row['error_after']:.4g} {row['unit']}"
            )
        else:
            lines.append(
                f"#   {row['label']} ({row['part']}): measured {row['measured']:.4g} "
                f"{row['unit']}, model {row['before']:.4g} ({_pct(row['error_before'])}) -> "
                f"{row['after']:.4g} ({_pct(row['error_after'])})"
            )
    return lines


def calibrated_toml(text: str, result) -> str:
    """``text`` (a vehicle TOML) with the fitted values of ``result`` written in."""
    lines = text.splitlines()
    for value in result.fitted:
        table, _, key = value.path.rpartition(".")
        lines = _set_key(lines, table, key, value.value, fit_comment(result, value))
    lines = _set_key(lines, "", "name", f"{result.base_vehicle.name}_calibrated", [])
    return "\n".join(summary_comment(result) + lines) + "\n"


def _set_key(lines: list[str], table: str, key: str, value, comment: list[str]) -> list[str]:
    start, end = table_span(lines, table)
    if start is None:  # no such table in the file yet: add it at the end
        lines = [*lines, "", f"[{table}]"]
        start, end = len(lines), len(lines)
    shown = f'"{value}"' if isinstance(value, str) else repr(float(value))
    key_line = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for i in range(start, end):
        if key_line.match(lines[i]):
            old = lines[i].strip()
            note = [f"#   was: {old}"] if comment else []
            return [*lines[:i], f"{key} = {shown}", *comment, *note, *lines[i + 1 :]]
    at = end
    while at > start and not lines[at - 1].strip():
        at -= 1
    return [*lines[:at], f"{key} = {shown}", *comment, *lines[at:]]


def write_pareto(result, out: Path, dpi: int = 130) -> tuple[Path, Path]:
    """The Pareto front of a pymoo calibration beside ``out``: ``<stem>_pareto.csv`` (one row
    per non-dominated point: parameters, objectives, the compromise marked) and
    ``<stem>_pareto.png`` (every point evaluated, the front and the compromise)."""
    import numpy as np

    s = result.search
    out = Path(out)
    csv_path = out.with_name(f"{out.stem}_pareto.csv")
    png_path = out.with_name(f"{out.stem}_pareto.png")
    names = [f"rms {n}" for n in s["objectives"]]
    paths = [v.path for v in result.fitted]
    x = s["values"]
    index = np.flatnonzero(s["front"])
    index = index[np.argsort(s["f"][index, 0], kind="stable")]
    buffer = io.StringIO()
    table = csv.writer(buffer, lineterminator="\n")
    table.writerow(["generation", *paths, *names, "compromise"])
    for i in index:
        cells = [str(int(s["generation"][i]))] + [f"{a:.10g}" for a in (*x[i], *s["f"][i])]
        table.writerow([*cells, "1" if i == s["compromise"] else "0"])
    with atomic_output(csv_path) as tmp:
        tmp.write_text(buffer.getvalue(), encoding="utf-8")
    _plot_pareto(s, names, png_path, dpi)
    return csv_path, png_path


def _plot_pareto(s: dict, names: list[str], path: Path, dpi: int) -> None:
    """Objective against objective for each pair (up to 3 pairs): every point by generation,
    the front joined, the compromise and the vehicle's own values marked."""
    from matplotlib.figure import Figure

    pairs = [(i, j) for j in range(len(names)) for i in range(j)][:3]
    fig = Figure(figsize=(5.2 * len(pairs), 4.4), layout="constrained")
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    f, front, c = s["f"], s["front"], s["compromise"]
    for ax, (i, j) in zip(axes, pairs, strict=True):
        sc = ax.scatter(f[:, i], f[:, j], c=s["generation"], cmap="viridis", s=14, alpha=0.7)
        order = [k for k in sorted(range(len(f)), key=lambda k: f[k, i]) if front[k]]
        ax.plot(
            f[order, i],
            f[order, j],
            "-o",
            color="tab:red",
            mfc="none",
            ms=7,
            lw=1.1,
            label="Pareto front",
        )
        ax.plot(*s["start_f"][[i, j]], "s", color="k", ms=7, label="the vehicle's values")
        ax.plot(f[c, i], f[c, j], "*", color="tab:orange", mec="k", ms=16, label="compromise")
        ax.set_xlabel(f"{names[i]} (scaled) [-]")
        ax.set_ylabel(f"{names[j]} (scaled) [-]")
        ax.set_xscale("symlog", linthresh=0.1)
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.colorbar(sc, ax=axes[-1], label="generation")
    fig.suptitle("calibration objectives: rms of each group's scaled residuals", fontsize=10)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")


def write_calibrated(result, out, source=None) -> Path:
    """Write the calibrated vehicle TOML to ``out`` and check it loads to the fitted values."""
    if source is None:
        source = result.base_vehicle.name
    _, text = vehicle_text(source)
    new_text = calibrated_toml(text, result)
    out = Path(out)
    with atomic_output(out) as tmp:
        tmp.write_text(new_text, encoding="utf-8")
    check = load_vehicle(out)
    for value in result.fitted:
        node = check.model_dump()
        for part in value.path.split("."):
            node = node[part]
        assert abs(node - value.value) <= 1e-9 * max(1.0, abs(value.value)), value.path
    return out
