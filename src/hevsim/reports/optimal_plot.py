"""Figure of the dynamic-programming bound: speed, SOC, engine mode and speed, ISA power —
with a forward run beside it when one is given (where the strategy departs from the best)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hevsim.reports._io import new_figure, save_figure
from hevsim.units import KM_H_PER_M_S, RPM_PER_RAD_S


def plot_optimal(bound, path: str | os.PathLike, forward=None) -> Path:
    """Write a PNG of the bound's trace (and a forward ``Result`` beside it).

    Parameters
    ----------
    bound : OptimalResult
    path : str or os.PathLike
        the PNG; written atomically
    forward : Result, optional
        a forward run of the same vehicle and cycle, drawn in grey

    Returns
    -------
    pathlib.Path
    """
    d = bound.data
    t = d["time_s"]
    t_step = t[:-1]
    rows = 4 if "soc" in d else 3
    fig = new_figure(10.0, 2.0 * rows + 0.6)
    axes = fig.subplots(rows, 1, sharex=True)
    s = bound.summary
    title = f"{s['vehicle']} on {s['cycle']}: least possible"
    if "fuel_kg" in s:
        title += f" fuel {1000 * s['fuel_kg']:.0f} g ({s['fuel_economy_km_per_l']:.2f} km/L)"
    fig.suptitle(title)
    ax = axes[0]
    ax.plot(t, d["vehicle_speed_m_s"] * KM_H_PER_M_S, color="tab:blue", lw=0.9)
    ax.set_ylabel("speed [km/h]")
    # (channel, scale, label, colour, per step): the bound's trace, the run's beside it
    panels = [
        ("engine_speed_rad_s", RPM_PER_RAD_S, "engine [rpm]", "tab:red", True),
        ("isa_electrical_power_w", 1e-3, "ISA electrical [kW]", "tab:purple", True),
    ]
    if "isa_electrical_power_w" not in d:
        # a conventional car with a stepped gearbox: its gear instead
        panels[1] = ("gear", 1.0, "gear", "tab:orange", True)
    if "soc" in d:
        panels.insert(0, ("soc", 100.0, "SOC [%]", "tab:green", False))
    for ax, (name, scale, label, colour, per_step) in zip(axes[1:], panels, strict=True):
        if per_step:
            ax.step(t_step, d[name] * scale, where="post", color=colour, lw=0.8, label="bound")
        else:
            ax.plot(t, d[name] * scale, color=colour, lw=1.0, label="bound")
        if forward is not None and name in forward.data:
            values = np.asarray(forward[name]) * scale
            ax.plot(forward.time_s, values, color="0.5", lw=0.6, label="forward run")
            ax.legend(loc="best", fontsize=8)
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, lw=0.4, alpha=0.6)
    return save_figure(fig, path)


def plot_score(score, path: str | os.PathLike) -> Path:
    """Write a PNG of where a run spends what the bound does not: per phase of the cycle's
    demand, and the coast and brake split by the bound's engine decision
    (:meth:`hevsim.optimal.Score.by_phase`), the run's fuel (or battery energy) less the
    bound's, each bar labelled with both.

    Parameters
    ----------
    score : Score
        from :func:`hevsim.score`
    path : str or os.PathLike
        the PNG; written atomically

    Returns
    -------
    pathlib.Path
    """
    shares = score.by_phase()
    if score.quantity == "fuel_kg":
        scale, unit, digits = 1000.0, "g", 1
    else:
        scale, unit, digits = 1.0, "kWh", 3
    labels = [f"{s.phase} ({s.seconds:.0f} s)" for s in shares]
    y = np.arange(len(shares))[::-1]
    gap = [scale * (s.forward - s.bound) for s in shares]
    fig = new_figure(9.0, 0.55 * len(shares) + 1.4)
    ax = fig.subplots(1, 1)
    # the phases dark, the split of coast and brake lighter
    colours = ["0.35" if "," not in s.phase else "0.65" for s in shares]
    ax.barh(y, gap, 0.6, color=colours)
    for yi, g, share in zip(y, gap, shares, strict=True):
        text = f"{scale * share.forward:.{digits}f} / {scale * share.bound:.{digits}f} {unit}"
        ax.annotate(
            text,
            (max(g, 0.0), yi),
            xytext=(4, 0),
            textcoords="offset points",
            va="center",
            fontsize=8,
        )
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlabel(f"run less bound [{unit}] (labels: run / bound)")
    ax.axvline(0.0, color="0.3", lw=0.6)
    ax.grid(True, axis="x", lw=0.4, alpha=0.6)
    ax.margins(x=0.25)
    s = score.optimal.summary
    ax.set_title(f"{s['vehicle']} on {s['cycle']}: {score.label}", fontsize=10)
    return save_figure(fig, path)
