"""Plot kinds for one run or several overlaid: what ``hevsim plot`` and the HTML report draw.

``plot(results, kind, path)`` writes one PNG. With one run the figures are those of
``hevsim run --plot`` (:mod:`hevsim.reports.run_plots`) plus the energy audit and fuel use; with
two or more (e.g. baseline vs HEV on one cycle) the runs are overlaid, each in its own colour
(``tab:`` colours in the order given), and ``fuel`` compares their fuel use and economy.

Kinds (:data:`PLOT_KINDS`):

=========  ==================================================================================
speed      reference and vehicle speed [km/h] with the tolerance band, and the speed error
soc        battery state of charge [%] and battery power [kW] (hybrids)
engine     engine speed [rpm], engine and ISA torque [N·m], fuel rate [g/s]
bsfc       fuelled engine operating points over the BSFC map, weighted by time [s] or fuel [g]
isa        ISA operating points over its efficiency map (hybrids)
ratio      IVT ratio [-] and clutch engagement [-] (a stepped automatic: gear and lock-up)
energy     energy audit: bars of the fuel and battery energy and where it went [kJ or MJ]
fuel       cumulative fuel [g] over time and the fuel economy [km/L] of each run
=========  ==================================================================================

A kind that does not apply to a run (SOC or ISA of a vehicle without a battery) still gives a
figure, saying so, so a report or a script never breaks on a baseline run.

References
----------
Cho & Vaughan, Part I: §5.1 and Table 7 (speed error), Fig. 4 (BSFC map), Fig. 5 (ISA map),
Fig. 11 (SOC), Table 9 (fuel economy).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hevsim.reports._io import new_figure, save_figure
from hevsim.reports.run_plots import (
    _bottom,
    _finish_time_axis,
    _headroom_ylim,
    _plot_engine,
    _plot_gear,
    _plot_genset,
    _plot_ratio,
    _plot_soc,
    _plot_speed,
    _top,
    operating_point_weights,
)
from hevsim.sim import maps
from hevsim.sim.audit import SINK_TERMS
from hevsim.sim.result import Result
from hevsim.units import KM_H_PER_M_S, RPM_PER_RAD_S

__all__ = ["PLOT_KINDS", "WEIGHTS", "energy_terms", "isa_operating_points", "plot", "run_labels"]

PLOT_KINDS = {
    "speed": "speed trace with reference, tolerance band and error",
    "soc": "battery state of charge and power",
    "engine": "engine speed, torque and fuel rate",
    "bsfc": "engine operating points over the BSFC map",
    "isa": "ISA operating points over its efficiency map",
    "ratio": "IVT ratio and clutch",
    "energy": "energy audit: where the fuel and battery energy went",
    "fuel": "fuel use and fuel economy",
}
"""Plot kind -> what it shows."""

WEIGHTS = ("time", "fuel")
"""Weightings of the ``bsfc`` operating points."""

_DPI = 150
_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown")
_ISA_ACTIVE_N_M = 0.5  # |ISA torque| below this [N·m] counts as idle, not an operating point


def _colour(i: int) -> str:
    return _COLOURS[i % len(_COLOURS)]


def run_labels(results: Sequence[Result]) -> list[str]:
    """Short legend labels: the vehicle names, with the cycle when runs differ in it."""
    cycles = {r.cycle.name for r in results}
    labels = [
        r.vehicle.name if len(cycles) == 1 else f"{r.vehicle.name}, {r.cycle.name}" for r in results
    ]
    if len(set(labels)) < len(labels):
        labels = [f"{lab} #{i + 1}" for i, lab in enumerate(labels)]
    return labels


def _title(results: Sequence[Result], what: str) -> str:
    if len(results) == 1:
        r = results[0]
        return f"{what} — vehicle {r.vehicle.name}, cycle {r.cycle.name}"
    cycles = sorted({r.cycle.name for r in results})
    return f"{what} — {' vs '.join(run_labels(results))}, cycle {', '.join(cycles)}"


#: kinds that draw an engine's channels; runs without an engine are left out of them
ENGINE_KINDS = ("engine", "bsfc", "fuel", "ratio")


def _has_engine(result) -> bool:
    return "engine_speed_rad_s" in result.data


def _not_applicable(results: Sequence[Result], what: str, message: str, path: Path) -> Path:
    fig = new_figure(8.0, 3.0)
    ax = fig.add_subplot()
    ax.set_axis_off()
    ax.set_title(_title(results, what))
    ax.text(0.5, 0.5, message, ha="center", va="center", fontsize=11, transform=ax.transAxes)
    return save_figure(fig, path, dpi=_DPI)


def _has_battery(result: Result) -> bool:
    return bool(result.vehicle.is_hybrid) and "soc" in result.data


def isa_operating_points(result: Result) -> tuple[np.ndarray, np.ndarray]:
    """ISA shaft speed [rad/s] and torque [N·m] of the samples where the ISA works.

    The ISA sits on the crankshaft (paper Fig. 1), so its speed is the engine speed; samples
    with ``|isa_torque_n_m|`` under 0.5 N·m are left out (the machine idles there).
    """
    d = result.data
    w = np.asarray(d["engine_speed_rad_s"], dtype=float)
    t = np.asarray(d["isa_torque_n_m"], dtype=float)
    keep = np.isfinite(w) & np.isfinite(t) & (np.abs(t) >= _ISA_ACTIVE_N_M)
    return w[keep], t[keep]


def energy_terms(result: Result) -> list[tuple[str, str, float]]:
    """The energy-audit bars of a run: (key, label, energy [J]), sources first.

    Sources: fuel (lower heating value) and the net chemical energy drawn from the battery
    (negative when the run left it fuller). Sinks: the terms of
    :data:`hevsim.sim.audit.SINK_TERMS`, the change of kinetic energy, and the residual
    (sources − sinks, the solver's conservation error).
    """
    a = result.audit
    rows = [("fuel_j", "fuel (LHV)", a["fuel_j"])]
    if result.vehicle.is_hybrid:
        rows.append(("battery_chemical_j", "battery, net drawn", a["battery_chemical_j"]))
    for key, _, label in SINK_TERMS:
        if key in ("isa_loss_j", "battery_loss_j") and not result.vehicle.is_hybrid:
            continue
        rows.append((key, label, a[key]))
    rows.append(("kinetic_energy_change_j", "kinetic energy change", a["kinetic_energy_change_j"]))
    rows.append(("residual_j", "residual (conservation check)", a["residual_j"]))
    return rows


# --- overlays of several runs ---------------------------------------------------------------


def _overlay_speed(results, labels, path: Path) -> Path:
    fig = new_figure(10.0, 6.0)
    ax, ax_err = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    ref_run = results[0]
    t0 = ref_run["time_s"]
    ref = ref_run["reference_speed_m_s"] * KM_H_PER_M_S
    tol = float(ref_run.summary["trace_tolerance_km_h"])
    ax.fill_between(
        t0,
        np.maximum(ref - tol, 0),
        ref + tol,
        color="0.5",
        alpha=0.18,
        lw=0,
        label=f"tolerance ±{tol:g} km/h",
    )
    ax.plot(t0, ref, color="k", lw=0.9, label=f"reference ({ref_run.cycle.name})")
    ax_err.axhspan(-tol, tol, color="0.5", alpha=0.12, lw=0)
    tops, errs = [ref + tol], []
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        t = r["time_s"]
        v = r["vehicle_speed_m_s"] * KM_H_PER_M_S
        err = v - r["reference_speed_m_s"] * KM_H_PER_M_S
        s = r.summary
        ax.plot(t, v, color=_colour(i), lw=0.9, ls="--", label=lab)
        ax_err.plot(
            t,
            err,
            color=_colour(i),
            lw=0.8,
            label=f"{lab}: rms {s['speed_error_rms_km_h']:.2f}, "
            f"peak {s['speed_error_peak_km_h']:.2f} km/h",
        )
        tops.append(v)
        errs.append(np.abs(err))
    ax.set_ylabel("speed [km/h]")
    _headroom_ylim(ax, 0.0, _top(*tops), 1.0)
    ax.legend(loc="upper right", fontsize=8, ncols=min(4, len(results) + 2))
    ax.set_title(_title(results, "Speed trace"))
    span = max(1.6 * tol, 1.1 * _top(*errs))
    ax_err.set_ylim(-span, 1.4 * span)
    ax_err.set_ylabel("speed error [km/h]")
    ax_err.legend(loc="upper right", fontsize=7, ncols=2)
    for a in (ax, ax_err):
        a.grid(True, alpha=0.3)
    _finish_time_axis(ax_err, t0)
    return save_figure(fig, path, dpi=_DPI)


def _overlay_soc(results, labels, path: Path) -> Path:
    hybrids = [
        (i, r, lab)
        for i, (r, lab) in enumerate(zip(results, labels, strict=True))
        if _has_battery(r)
    ]
    if not hybrids:
        return _not_applicable(
            results, "Battery state of charge", "none of these vehicles has a battery", path
        )
    fig = new_figure(10.0, 5.5)
    ax_s, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    socs, powers = [], []
    for i, r, lab in hybrids:
        soc = 100.0 * np.asarray(r["soc"], dtype=float)
        p_kw = np.asarray(r["battery_power_w"], dtype=float) / 1000.0
        ax_s.plot(
            r["time_s"],
            soc,
            color=_colour(i),
            lw=1.0,
            label=f"{lab}: {soc[0]:.1f} → {soc[-1]:.1f} %",
        )
        ax_p.plot(r["time_s"], p_kw, color=_colour(i), lw=0.8, label=lab)
        socs.append(soc)
        powers.append(p_kw)
    others = [lab for r, lab in zip(results, labels, strict=True) if not _has_battery(r)]
    if others:
        ax_s.plot([], [], " ", label=f"no battery: {', '.join(others)}")
    low, high = _bottom(*socs), _top(*socs)
    pad = max(0.5, 0.1 * (high - low))
    _headroom_ylim(ax_s, low - pad, high + pad, 1.0)
    ax_s.set_ylabel("state of charge [%]")
    ax_s.legend(loc="upper right", fontsize=8, ncols=2)
    ax_s.set_title(_title(results, "Battery state of charge"))
    ax_p.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_p, min(_bottom(*powers), 0.0), max(_top(*powers), 0.0), 0.5)
    ax_p.set_ylabel("battery power [kW]\n(> 0 discharging)")
    ax_p.legend(loc="upper right", fontsize=8, ncols=2)
    for a in (ax_s, ax_p):
        a.grid(True, alpha=0.3)
    _finish_time_axis(ax_p, results[0]["time_s"])
    return save_figure(fig, path, dpi=_DPI)


def _overlay_engine(results, labels, path: Path) -> Path:
    fig = new_figure(10.0, 7.5)
    ax_w, ax_t, ax_f = fig.subplots(3, 1, sharex=True)
    speeds, torques, fuels = [], [], []
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        t = r["time_s"]
        w = r["engine_speed_rad_s"] * RPM_PER_RAD_S
        ax_w.plot(t, w, color=_colour(i), lw=0.9, label=lab)
        ax_t.plot(t, r["engine_torque_n_m"], color=_colour(i), lw=0.9, label=f"{lab}: engine")
        torques.append(r["engine_torque_n_m"])
        if r.vehicle.is_hybrid:
            ax_t.plot(t, r["isa_torque_n_m"], color=_colour(i), lw=0.8, ls=":", label=f"{lab}: ISA")
            torques.append(r["isa_torque_n_m"])
        f = r["fuel_rate_kg_s"] * 1000.0
        ax_f.plot(
            t, f, color=_colour(i), lw=0.9, label=f"{lab}: {1000 * r.summary['fuel_kg']:.1f} g"
        )
        speeds.append(w)
        fuels.append(f)
    ax_w.set_ylabel("engine speed [rpm]")
    _headroom_ylim(ax_w, 0.0, _top(*speeds), 100.0)
    ax_w.set_title(_title(results, "Engine"))
    ax_t.axhline(0.0, color="0.4", lw=0.5)
    ax_t.set_ylabel("torque [N·m]")
    _headroom_ylim(ax_t, min(_bottom(*torques), 0.0), _top(*torques), 10.0)
    ax_f.set_ylabel("fuel rate [g/s]")
    _headroom_ylim(ax_f, 0.0, _top(*fuels), 0.1)
    for a in (ax_w, ax_t, ax_f):
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8, ncols=min(4, 2 * len(results)))
    _finish_time_axis(ax_f, results[0]["time_s"])
    return save_figure(fig, path, dpi=_DPI)


def _overlay_bsfc(results, labels, path: Path, weight: str) -> Path:
    emap = maps.engine_map(results[0].vehicle.engine)
    fig = new_figure(8.5, 5.8)
    ax = fig.add_subplot()
    speed_rpm = emap.speed_grid_rad_s * RPM_PER_RAD_S
    nn, tt = np.meshgrid(speed_rpm, emap.torque_grid_n_m, indexing="ij")
    bsfc = np.where(
        tt <= np.interp(nn, speed_rpm, emap.full_load_torque_n_m)[:, :] + 1e-9,
        emap.bsfc_g_kwh,
        np.nan,
    )
    levels = [230, 240, 250, 260, 280, 300, 350, 400, 500, 600, 800]
    levels = [lv for lv in levels if lv >= np.floor(emap.min_bsfc_g_kwh)]
    filled = ax.contourf(nn, tt, bsfc, levels=levels, cmap="viridis_r", alpha=0.45, extend="both")
    lines = ax.contour(nn, tt, bsfc, levels=levels, colors="k", linewidths=0.5)
    ax.clabel(lines, fmt="%d", fontsize=7)
    fig.colorbar(filled, ax=ax, label="BSFC [g/kWh]")
    ax.plot(speed_rpm, emap.full_load_torque_n_m, color="k", lw=2.4, label="full load")
    unit = "s" if weight == "time" else "g"
    all_w = []
    pts = []
    for r in results:
        w, tq, wt = operating_point_weights(r, by=weight)
        pts.append((w, tq, wt))
        all_w.append(wt)
    top = max((float(x.max()) for x in all_w if x.size), default=1.0) or 1.0
    markers = ("o", "s", "^", "D", "v", "P")
    for i, ((w, tq, wt), lab) in enumerate(zip(pts, labels, strict=True)):
        if not w.size:
            ax.plot([], [], " ", label=f"{lab}: never fuelled")
            continue
        ax.scatter(
            w * RPM_PER_RAD_S,
            tq,
            s=6 + 90 * wt / top,
            color=_colour(i),
            alpha=0.55,
            marker=markers[i % len(markers)],
            edgecolors="none",
            label=f"{lab} ({wt.sum():.1f} {unit} fuelled)",
        )
    ax.set_xlim(emap.idle_speed_rad_s * RPM_PER_RAD_S * 0.5, speed_rpm[-1])
    ax.set_ylim(
        min(0.0, _bottom(*[p[1] for p in pts])), float(emap.full_load_torque_n_m.max()) * 1.1
    )
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("brake torque [N·m]")
    what = "time [s]" if weight == "time" else "fuel [g]"
    ax.set_title(_title(results, f"Engine operating points, marker size ∝ {what}"), fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path, dpi=_DPI)


def _overlay_ratio(results, labels, path: Path) -> Path:
    fig = new_figure(10.0, 6.0)
    ax_r, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    ratios = []
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        ax_r.plot(r["time_s"], r["ratio"], color=_colour(i), lw=0.9, label=lab)
        ax_c.plot(r["time_s"], r["clutch_engagement"], color=_colour(i), lw=1.0, label=lab)
        ratios.append(r["ratio"])
    ax_r.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_r, min(_bottom(*ratios), 0.0), _top(*ratios), 0.5)
    ax_r.set_ylabel(r"IVT ratio $R_{TX} = \omega_{out}/\omega_{in}$ [-]")
    ax_r.set_title(_title(results, "IVT ratio and clutch"))
    ax_c.set_ylim(-0.08, 1.3)
    ax_c.set_ylabel("clutch engagement [-]")
    for a in (ax_r, ax_c):
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8, ncols=min(4, len(results)))
    _finish_time_axis(ax_c, results[0]["time_s"])
    return save_figure(fig, path, dpi=_DPI)


def _energy(results, labels, path: Path) -> Path:
    # union of the bars in the order of the first run that has each
    order: list[tuple[str, str]] = []
    values = []
    for r in results:
        terms = energy_terms(r)
        values.append({k: v for k, _, v in terms})
        for k, label, _ in terms:
            if k not in [o[0] for o in order]:
                order.append((k, label))
    canonical = ["fuel_j", "battery_chemical_j"] + [k for k, _, _ in SINK_TERMS]
    canonical += ["kinetic_energy_change_j", "residual_j"]
    order.sort(key=lambda kl: canonical.index(kl[0]))
    big = max(abs(v) for vals in values for v in vals.values())
    scale, unit = (1e6, "MJ") if big >= 5e6 else (1e3, "kJ")
    n = len(results)
    fig = new_figure(10.0, 1.2 + 0.42 * len(order) * max(1, 0.6 * n))
    ax = fig.add_subplot()
    height = 0.8 / n
    y0 = np.arange(len(order))[::-1].astype(float)
    for i, (vals, lab) in enumerate(zip(values, labels, strict=True)):
        fuel = vals.get("fuel_j", 0.0)
        y = y0 + (n - 1 - 2 * i) * height / 2
        e = np.array([vals.get(k, np.nan) for k, _ in order]) / scale
        bars = ax.barh(
            y, np.nan_to_num(e), height=height * 0.92, color=_colour(i), alpha=0.8, label=lab
        )
        for bar, (k, _), v in zip(bars, order, e, strict=True):
            if not np.isfinite(v):
                continue
            pct = f" ({100 * v * scale / fuel:.1f} %)" if fuel > 0 and k != "fuel_j" else ""
            shown = f"{v:.3g}" if abs(v) * scale >= 1e-6 * big else "0"
            ax.annotate(
                f"{shown}{pct}",
                (max(v, 0.0), bar.get_y() + bar.get_height() / 2),
                xytext=(3, 0),
                textcoords="offset points",
                va="center",
                fontsize=7,
            )
    ax.set_yticks(y0, [label for _, label in order], fontsize=8)
    ax.axvline(0.0, color="0.3", lw=0.6)
    n_src = sum(1 for k, _ in order if k in ("fuel_j", "battery_chemical_j"))
    ax.axhline(len(order) - n_src - 0.5, color="0.5", lw=0.8, ls="--")
    ax.text(
        0.99,
        1.0 - 0.5 / len(order),
        "sources",
        transform=ax.transAxes,
        ha="right",
        va="center",
        fontsize=8,
        color="0.35",
    )
    lo = min(0.0, min(np.nanmin([vals.get(k, 0.0) for k, _ in order]) for vals in values) / scale)
    ax.set_xlim(lo * 1.15, big / scale * 1.25)
    ax.set_xlabel(f"energy [{unit}]  (percentages of the fuel energy)")
    ax.set_title(
        _title(results, "Energy audit: where the fuel and battery energy went"), fontsize=10
    )
    ax.grid(True, axis="x", alpha=0.3)
    if n > 1:
        ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path, dpi=_DPI)


def _fuel(results, labels, path: Path) -> Path:
    fig = new_figure(10.0, 5.0)
    ax_c, ax_b = fig.subplots(1, 2, width_ratios=(2.2, 1.0))
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        ax_c.plot(
            r["time_s"],
            1000.0 * np.asarray(r["fuel_mass_kg"]),
            color=_colour(i),
            lw=1.1,
            label=f"{lab}: {1000 * r.summary['fuel_kg']:.1f} g",
        )
    ax_c.set_ylabel("fuel burnt [g]")
    ax_c.legend(loc="upper left", fontsize=8)
    ax_c.grid(True, alpha=0.3)
    _finish_time_axis(ax_c, results[0]["time_s"])
    ax_c.set_title(_title(results, "Fuel use"), fontsize=10)

    x = np.arange(len(results))
    fe = np.array([r.summary["fuel_economy_km_per_l"] for r in results], dtype=float)
    fe_plot = np.where(np.isfinite(fe), fe, 0.0)
    bars = ax_b.bar(
        x,
        fe_plot,
        color=[_colour(i) for i in range(len(results))],
        alpha=0.8,
        width=0.6,
        label="as run",
    )
    corr = [r.summary.get("fuel_economy_corrected_km_per_l") for r in results]
    if any(c is not None for c in corr):
        cx = [i for i, c in enumerate(corr) if c is not None]
        cy = [corr[i] for i in cx]
        ax_b.scatter(cx, cy, marker="_", s=900, color="k", lw=2, label="SOC-corrected", zorder=3)
    from .compare import comparison_references, unpaired_note

    refs = comparison_references(results)
    for bar, v, ref in zip(bars, fe, refs, strict=True):
        text = f"{v:.2f}" if np.isfinite(v) else "no fuel"
        base = fe[ref] if ref is not None else np.nan
        if np.isfinite(v) and np.isfinite(base) and base > 0:  # only on the same cycle
            text += f"\n{100 * (v / base - 1):+.1f} %"
        ax_b.annotate(
            text,
            (bar.get_x() + bar.get_width() / 2, bar.get_height()),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            fontsize=8,
        )
    ax_b.set_xticks(x, labels, fontsize=8, rotation=20 if len(results) > 2 else 0)
    ax_b.set_ylabel("fuel economy [km/L]")
    ax_b.set_ylim(0.0, 1.3 * max(_top(fe_plot, np.array([c for c in corr if c is not None])), 1.0))
    ax_b.grid(True, axis="y", alpha=0.3)
    ax_b.legend(loc="upper left", fontsize=8, markerscale=0.3)
    ax_b.set_title("Fuel economy (vs the first run on the same cycle)", fontsize=10)
    unpaired = unpaired_note(results, labels)
    if unpaired:
        fig.text(0.5, 0.005, unpaired, ha="center", va="bottom", fontsize=7, color="tab:red")
    return save_figure(fig, path, dpi=_DPI)


def _isa(results, labels, path: Path) -> Path:
    from hevsim.reports.electric_plot import plot_isa_efficiency

    hybrids = [r for r in results if r.vehicle.isa is not None]  # (a series hybrid has none)
    if not hybrids:
        return _not_applicable(
            results,
            "ISA operating points",
            "no ISA: " + ", ".join(labels) + " has no integrated starter-alternator",
            path,
        )
    speed = np.concatenate([isa_operating_points(r)[0] for r in hybrids])
    torque = np.concatenate([isa_operating_points(r)[1] for r in hybrids])
    return plot_isa_efficiency(maps.isa_map(hybrids[0].vehicle.isa), path, (speed, torque))


def plot(
    results: Result | Sequence[Result],
    kind: str,
    path: str | os.PathLike,
    *,
    weight: str = "time",
    labels: Sequence[str] | None = None,
) -> Path:
    """Draw one plot kind of one run, or of several runs overlaid, as a PNG.

    Parameters
    ----------
    results : Result or sequence of Result
        One run, or several (e.g. baseline and HEV on the same cycle) to overlay.
    kind : str
        One of :data:`PLOT_KINDS`.
    path : str or os.PathLike
        The PNG to write; parent folders are created, the file is replaced atomically.
    weight : {"time", "fuel"}
        ``bsfc`` only: weight each operating-point bin by the time spent there [s] or by the
        fuel burnt there [g].
    labels : sequence of str, optional
        Legend labels of the runs; default :func:`run_labels`.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        For an unknown ``kind`` or ``weight``, no runs, or labels that do not match the runs.
    TypeError
        If a run is not a :class:`~hevsim.Result`.
    """
    runs = [results] if isinstance(results, Result) else list(results)
    if not runs:
        raise ValueError("plot: no results given")
    for r in runs:
        if not isinstance(r, Result):
            raise TypeError(f"plot: expected hevsim Result objects, got {type(r).__name__}")
    if kind not in PLOT_KINDS:
        raise ValueError(f"plot: unknown kind {kind!r}; choose one of {', '.join(PLOT_KINDS)}")
    if weight not in WEIGHTS:
        raise ValueError(f"plot: weight must be one of {', '.join(WEIGHTS)}, got {weight!r}")
    labels = list(labels) if labels is not None else run_labels(runs)
    if len(labels) != len(runs):
        raise ValueError(f"plot: {len(labels)} labels for {len(runs)} results")
    path = Path(path)
    if kind in ENGINE_KINDS:
        kept = [(r, lab) for r, lab in zip(runs, labels, strict=True) if _has_engine(r)]
        if not kept:
            names = ", ".join(sorted({r.vehicle.name for r in runs}))
            return _not_applicable(
                runs, PLOT_KINDS[kind], f"{names}: no engine (a battery-electric vehicle)", path
            )
        runs, labels = [r for r, _ in kept], [lab for _, lab in kept]
    single = len(runs) == 1
    r = runs[0]
    if kind == "speed":
        return _plot_speed(r, path) if single else _overlay_speed(runs, labels, path)
    if kind == "soc":
        if single:
            if not _has_battery(r):
                return _not_applicable(
                    runs,
                    "Battery state of charge",
                    f"vehicle {r.vehicle.name} has no battery: no state of charge",
                    path,
                )
            return _plot_soc(r, path)
        return _overlay_soc(runs, labels, path)
    if kind == "engine":
        return _plot_engine(r, path) if single else _overlay_engine(runs, labels, path)
    if kind == "bsfc":
        if single:
            from hevsim.reports.engine_plot import plot_bsfc_map

            speed, torque, wt = operating_point_weights(r, by=weight)
            what = "time [s]" if weight == "time" else "fuel [g]"
            return plot_bsfc_map(
                maps.engine_map(r.vehicle.engine),
                path,
                operating_points=(speed, torque, wt) if wt.size else None,
                title=_title(runs, f"Engine operating points weighted by {what}"),
                weight_label=what,
            )
        return _overlay_bsfc(runs, labels, path, weight)
    if kind == "isa":
        return _isa(runs, labels, path)
    if kind == "ratio":
        # a stepped automatic has a gear, not an IVT ratio: its gear and lock-up instead
        with_ratio = [
            (run, lab) for run, lab in zip(runs, labels, strict=True) if "ratio" in run.data
        ]
        if not with_ratio and "generator_torque_n_m" in r.data:  # a series hybrid: its genset
            return _plot_genset(r, path)
        if not with_ratio:
            return _plot_gear(r, path)
        if len(with_ratio) == 1:
            return _plot_ratio(with_ratio[0][0], path)
        return _overlay_ratio([w[0] for w in with_ratio], [w[1] for w in with_ratio], path)
    if kind == "energy":
        return _energy(runs, labels, path)
    return _fuel(runs, labels, path)
