"""Figures of one simulated run: speed trace, engine, transmission, operating points and SOC.

This is what ``hevsim run --plot`` draws. Every figure is a fresh Agg figure written atomically
(:mod:`hevsim.reports._io`); nothing goes through ``pyplot``.

References
----------
B. Cho and N. D. Vaughan, "Dynamic simulation model of a hybrid powertrain and controller using
co-simulation — Part I: powertrain modelling", Int. J. Automotive Technology, §5.1 (speed error
and its tolerance, Table 7), Fig. 4 (BSFC map), Fig. 11 (SOC over the cycles).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from hevsim.reports._io import new_figure, save_figure
from hevsim.reports.engine_plot import plot_bsfc_map
from hevsim.sim import maps
from hevsim.sim.result import Result
from hevsim.units import KM_H_PER_M_S, RPM_PER_RAD_S

__all__ = ["SOC_MIN_SWING", "operating_point_weights", "plot_engine_thermal", "plot_run"]

_DPI = 150

SOC_MIN_SWING = 1e-6
"""Smallest SOC swing [-] over a run for it to count as varying (a hybrid's SOC figure)."""

_OP_SPEED_BIN_RAD_S = 100.0 / RPM_PER_RAD_S  # 100 rpm cells for the operating-point histogram
_OP_TORQUE_BINS = 25  # torque cells between zero and the full-load maximum
_LEGEND_HEADROOM = 1.25  # y range above the data's top, so an upper legend covers no curve


def safe_prefix(prefix: str) -> str:
    """``prefix`` fit for a file name: letters, digits, ``.``, ``-`` and ``_`` kept, anything
    else (a path separator too) made ``_``; "run" when nothing is left."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", prefix).strip("._")
    return safe or "run"


def _sample_durations_s(time_s: np.ndarray) -> np.ndarray:
    """Time [s] each log sample stands for: half the gap to each neighbour."""
    if time_s.size < 2:
        return np.zeros_like(time_s)
    gaps = np.diff(time_s)
    d = np.empty_like(time_s)
    d[0] = 0.5 * gaps[0]
    d[-1] = 0.5 * gaps[-1]
    d[1:-1] = 0.5 * (gaps[:-1] + gaps[1:])
    return d


def operating_point_weights(
    result: Result, by: str = "time"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The engine's fuelled operating points, binned and weighted by the time spent in each bin.

    Parameters
    ----------
    result : Result
        A simulated run.
    by : {"time", "fuel"}
        Weight of a bin: the time spent there [s] (default) or the fuel burnt there [g].

    Returns
    -------
    speed_rad_s, torque_n_m, weight : numpy.ndarray
        One entry per occupied cell of a 100 rpm × (max torque / 25) grid: the time-weighted mean
        engine speed [rad/s] and brake torque [N·m] of the fuelled samples in the cell, and the
        time [s] spent there (``by="time"``; the times sum to the fuelled time of the log) or the
        fuel [g] burnt there (``by="fuel"``: fuel rate × sample time, summing to the fuel of the
        run). Empty arrays when the engine was never fuelled.

    Notes
    -----
    A sample counts as fuelled when ``fuel_on`` is set and the fuel rate is positive; each
    sample stands for half the time to each neighbouring log sample (so the sum is exact for a
    uniform log and its ends). Binning keeps the scatter readable over a 2000-s cycle logged at
    10 Hz, where the raw points would pile on the idle point.
    """
    if by not in ("time", "fuel"):
        raise ValueError(f"operating_point_weights: by must be 'time' or 'fuel', got {by!r}")
    d = result.data
    t = np.asarray(d["time_s"], dtype=float)
    dur = _sample_durations_s(t)
    fuel_g = np.asarray(d["fuel_rate_kg_s"], dtype=float) * 1000.0 * dur
    w = np.asarray(d["engine_speed_rad_s"], dtype=float)
    tq = np.asarray(d["engine_torque_n_m"], dtype=float)
    fuelled = (
        (np.asarray(d["fuel_on"]) > 0.5)
        & (np.asarray(d["fuel_rate_kg_s"]) > 0.0)
        & np.isfinite(w)
        & np.isfinite(tq)
        & (dur > 0.0)
    )
    if not np.any(fuelled):
        empty = np.zeros(0)
        return empty, empty.copy(), empty.copy()
    w, tq, dur, fuel_g = w[fuelled], tq[fuelled], dur[fuelled], fuel_g[fuelled]
    emap = maps.engine_map(result.vehicle.engine)
    t_top = float(np.max(emap.full_load_torque_n_m))
    w_edges = np.arange(
        0.0, max(emap.max_speed_rad_s, w.max()) + _OP_SPEED_BIN_RAD_S, _OP_SPEED_BIN_RAD_S
    )
    t_step = t_top / _OP_TORQUE_BINS
    t_lo = min(0.0, np.floor(tq.min() / t_step) * t_step)
    t_edges = np.arange(t_lo, max(t_top, tq.max()) + 1.5 * t_step, t_step)
    time_in = np.histogram2d(w, tq, bins=(w_edges, t_edges), weights=dur)[0]
    w_sum = np.histogram2d(w, tq, bins=(w_edges, t_edges), weights=dur * w)[0]
    t_sum = np.histogram2d(w, tq, bins=(w_edges, t_edges), weights=dur * tq)[0]
    occupied = time_in > 0.0
    seconds = time_in[occupied]
    if by == "fuel":
        grams = np.histogram2d(w, tq, bins=(w_edges, t_edges), weights=fuel_g)[0][occupied]
        return w_sum[occupied] / seconds, t_sum[occupied] / seconds, grams
    return w_sum[occupied] / seconds, t_sum[occupied] / seconds, seconds


def _title(result: Result, what: str) -> str:
    return f"{what} — vehicle {result.vehicle.name}, cycle {result.cycle.name}"


def _top(*arrays) -> float:
    """Largest finite value of the arrays (0 if none)."""
    tops = [
        float(np.max(a[np.isfinite(a)])) for a in map(np.asarray, arrays) if np.isfinite(a).any()
    ]
    return max(tops, default=0.0)


def _bottom(*arrays) -> float:
    """Smallest finite value of the arrays (0 if none)."""
    return -_top(*(-np.asarray(a) for a in arrays))


def _headroom_ylim(ax, low: float, high: float, minimum_span: float) -> None:
    """y limits from ``low`` to ``high`` with room on top for the legend."""
    span = max(high - low, minimum_span)
    ax.set_ylim(low - 0.04 * span if low < 0.0 else low, low + _LEGEND_HEADROOM * span)


def _finish_time_axis(ax, t: np.ndarray) -> None:
    ax.set_xlabel("time [s]")
    if t.size > 1 and t[-1] > t[0]:
        ax.set_xlim(t[0], t[-1])


def _plot_speed(result: Result, path: Path) -> Path:
    d = result.data
    t = d["time_s"]
    ref = d["reference_speed_m_s"] * KM_H_PER_M_S
    veh = d["vehicle_speed_m_s"] * KM_H_PER_M_S
    tol = float(result.summary["trace_tolerance_km_h"])
    err = veh - ref
    miss = np.abs(err) > tol

    fig = new_figure(10.0, 6.0)
    ax, ax_err = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    ax.fill_between(
        t,
        np.maximum(ref - tol, 0.0),
        ref + tol,
        color="tab:blue",
        alpha=0.18,
        lw=0,
        label=f"tolerance ±{tol:g} km/h",
    )
    ax.plot(t, ref, color="k", lw=0.9, label="reference")
    ax.plot(t, veh, color="tab:red", lw=0.9, ls="--", label="vehicle")
    ax.set_ylabel("speed [km/h]")
    _headroom_ylim(ax, 0.0, _top(ref + tol, veh), 1.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncols=3)
    ax.set_title(_title(result, "Speed trace"))

    ax_err.axhspan(-tol, tol, color="tab:blue", alpha=0.12, lw=0)
    ax_err.axhline(tol, color="tab:blue", lw=0.8, ls="--", label=f"±{tol:g} km/h")
    ax_err.axhline(-tol, color="tab:blue", lw=0.8, ls="--")
    ax_err.plot(t, err, color="k", lw=0.8, label="vehicle − reference")
    if np.any(miss):
        # shade only the excess beyond the band, on whichever side it is
        ax_err.fill_between(
            t,
            err,
            np.sign(err) * tol,
            where=miss,
            color="tab:red",
            alpha=0.6,
            lw=0,
            label="outside tolerance",
        )
    s = result.summary
    ax_err.text(
        0.01,
        0.95,
        f"rms {s['speed_error_rms_km_h']:.2f} km/h, peak {s['speed_error_peak_km_h']:.2f} km/h"
        f" at {s['speed_error_peak_time_s']:.1f} s, outside {s['trace_miss_time_s']:.1f} s",
        transform=ax_err.transAxes,
        va="top",
        fontsize=8,
        bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": "0.7", "alpha": 0.85},
    )
    span = max(1.6 * tol, 1.1 * _top(np.abs(err)))
    ax_err.set_ylim(-span, 1.3 * span)  # room above for the legend and the figures
    ax_err.set_ylabel("speed error [km/h]")
    ax_err.grid(True, alpha=0.3)
    ax_err.legend(loc="upper right", fontsize=8, ncols=3)
    _finish_time_axis(ax_err, t)
    return save_figure(fig, path, dpi=_DPI)


def _plot_engine(result: Result, path: Path) -> Path:
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 7.5)
    ax_w, ax_t, ax_f = fig.subplots(3, 1, sharex=True)
    w_rpm = d["engine_speed_rad_s"] * RPM_PER_RAD_S
    speeds = [w_rpm]
    if "engine_speed_target_rad_s" in d:  # a stepped gearbox sets no engine-speed target
        target_rpm = d["engine_speed_target_rad_s"] * RPM_PER_RAD_S
        ax_w.plot(
            t, target_rpm, color="0.45", lw=1.0, ls="--", label="target (supervisory controller)"
        )
        speeds.append(target_rpm)
    if "turbine_speed_rad_s" in d:
        turbine_rpm = d["turbine_speed_rad_s"] * RPM_PER_RAD_S
        ax_w.plot(t, turbine_rpm, color="tab:orange", lw=0.8, label="converter turbine")
        speeds.append(turbine_rpm)
    ax_w.plot(t, w_rpm, color="tab:blue", lw=0.9, label="engine")
    ax_w.set_ylabel("engine speed [rpm]")
    _headroom_ylim(ax_w, 0.0, _top(*speeds), 100.0)
    ax_w.legend(loc="upper right", fontsize=8, ncols=2)
    ax_w.set_title(_title(result, "Engine"))

    ax_t.plot(t, d["engine_torque_n_m"], color="tab:red", lw=0.9, label="engine brake torque")
    torques = [d["engine_torque_n_m"]]
    if "generator_torque_n_m" in d:  # a series hybrid: the generator shares the shaft
        ax_t.plot(t, d["generator_torque_n_m"], color="tab:green", lw=0.9, label="generator")
        torques.append(d["generator_torque_n_m"])
    elif result.vehicle.is_hybrid:
        ax_t.plot(t, d["isa_torque_n_m"], color="tab:green", lw=0.9, label="ISA torque")
        torques.append(d["isa_torque_n_m"])
    ax_t.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_t, min(_bottom(*torques), 0.0), _top(*torques), 10.0)
    ax_t.set_ylabel("torque [N·m]")
    ax_t.legend(loc="upper right", fontsize=8, ncols=2)

    fuel_g_s = d["fuel_rate_kg_s"] * 1000.0
    ax_f.fill_between(t, fuel_g_s, 0.0, color="tab:orange", alpha=0.35, lw=0)
    ax_f.plot(t, fuel_g_s, color="tab:orange", lw=0.9, label="fuel rate")
    cut = np.asarray(d["fuel_on"]) < 0.5
    if np.any(cut):
        ax_f.fill_between(
            t,
            0.0,
            1.0,
            where=cut,
            transform=ax_f.get_xaxis_transform(),
            color="0.6",
            alpha=0.25,
            lw=0,
            label="fuel cut / engine off",
        )
    s = result.summary
    ax_f.text(
        0.01,
        0.95,
        f"fuel {1000.0 * s['fuel_kg']:.1f} g, {s['fuel_economy_km_per_l']:.2f} km/L",
        transform=ax_f.transAxes,
        va="top",
        fontsize=8,
        bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": "0.7", "alpha": 0.85},
    )
    ax_f.set_ylabel("fuel rate [g/s]")
    _headroom_ylim(ax_f, 0.0, _top(fuel_g_s), 0.1)
    ax_f.legend(loc="upper right", fontsize=8, ncols=2)
    for ax in (ax_w, ax_t, ax_f):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_f, t)
    return save_figure(fig, path, dpi=_DPI)


def _plot_ratio(result: Result, path: Path) -> Path:
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 6.0)
    ax_r, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    ax_r.plot(t, d["ratio_command"], color="0.45", lw=1.0, ls="--", label="command (TCU)")
    ax_r.plot(t, d["ratio"], color="tab:blue", lw=0.9, label="ratio")
    sync = maps.ivt_map(result.vehicle.ivt).synchronous_ratio
    ax_r.axhline(sync, color="tab:purple", lw=0.8, ls=":", label=f"synchronous ({sync:.3g})")
    ax_r.axhline(0.0, color="0.4", lw=0.5)
    r_all = (d["ratio"], d["ratio_command"], np.array([sync]))
    _headroom_ylim(ax_r, min(_bottom(*r_all), 0.0), _top(*r_all), 0.5)
    ax_r.set_ylabel(r"IVT ratio $R_{TX} = \omega_{out}/\omega_{in}$ [-]")
    ax_r.legend(loc="upper right", fontsize=8, ncols=3)
    ax_r.set_title(_title(result, "IVT ratio and clutch"))

    ax_c.plot(t, d["clutch_engagement"], color="tab:green", lw=1.2, label="engagement")
    ax_c.step(
        t, d["clutch_locked"], where="post", color="k", lw=0.8, ls="--", label="locked (1 = yes)"
    )
    ax_c.set_ylim(-0.08, 1.3)
    ax_c.set_yticks([0.0, 0.5, 1.0])
    ax_c.set_ylabel("clutch [-]")
    ax_c.legend(loc="upper right", fontsize=8, ncols=2)
    for ax in (ax_r, ax_c):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_c, t)
    return save_figure(fig, path, dpi=_DPI)


def _plot_gear(result: Result, path: Path) -> Path:
    """Engaged gear and the converter's lock-up of a stepped automatic."""
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 5.5)
    ax_g, ax_l = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    gear = np.asarray(d["gear"], dtype=float)
    ax_g.step(t, gear, where="post", color="tab:blue", lw=1.0, label="engaged gear")
    n_gears = result.vehicle.gearbox.n_gears
    ax_g.set_ylim(0.5, n_gears + 0.5)
    ax_g.set_yticks(range(1, n_gears + 1))
    ax_g.set_ylabel("gear [-]")
    shifts = result.summary.get("shifts_per_km", float("nan"))
    ax_g.set_title(_title(result, f"Gear and lock-up ({shifts:.2f} shifts/km)"))
    ax_l.plot(t, d["lockup_engagement"], color="tab:green", lw=1.0, label="lock-up engagement")
    ax_l.set_ylim(-0.08, 1.15)
    ax_l.set_ylabel("lock-up [-]")
    for ax in (ax_g, ax_l):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    _finish_time_axis(ax_l, t)
    return save_figure(fig, path, dpi=_DPI)


def _plot_lever(result: Result, path: Path) -> Path:
    """Speeds of the power-split's three shafts (engine on the carrier, MG1 on the sun, MG2
    on the ring) [rpm] and both machines' torques [N m]."""
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 6.0)
    ax_w, ax_t = fig.subplots(2, 1, sharex=True, height_ratios=(1.5, 1.0))
    rpm = 30.0 / np.pi
    ax_w.plot(t, rpm * d["engine_speed_rad_s"], color="tab:red", lw=0.9, label="engine (carrier)")
    ax_w.plot(t, rpm * d["mg1_speed_rad_s"], color="tab:blue", lw=0.9, label="MG1 (sun)")
    ax_w.plot(t, rpm * d["mg2_speed_rad_s"], color="tab:green", lw=0.9, label="MG2")
    ax_w.set_ylabel("speed [rpm]")
    starts = result.summary.get("engine_starts", float("nan"))
    ax_w.set_title(_title(result, f"Power-split lever ({starts:.0f} engine starts)"))
    ax_t.plot(t, d["mg1_torque_n_m"], color="tab:blue", lw=0.9, label="MG1 torque")
    ax_t.plot(t, d["isa_torque_n_m"], color="tab:green", lw=0.9, label="MG2 torque")
    ax_t.set_ylabel("torque [N m]")
    for ax in (ax_w, ax_t):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    _finish_time_axis(ax_t, t)
    return save_figure(fig, path, dpi=_DPI)


def _plot_genset(result: Result, path: Path) -> Path:
    """A series hybrid's electrical power flows: the traction motor's draw, what the genset
    delivers to the DC bus, and the battery's share; the genset's starts marked."""
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 5.5)
    ax_p, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    motor_kw = np.asarray(d["isa_electrical_power_w"], dtype=float) / 1000.0
    genset_kw = -np.asarray(d["generator_electrical_power_w"], dtype=float) / 1000.0
    battery_kw = np.asarray(d["battery_power_w"], dtype=float) / 1000.0
    ax_p.plot(t, motor_kw, color="tab:blue", lw=0.8, label="traction motor (electrical)")
    ax_p.fill_between(t, genset_kw, 0.0, color="tab:orange", alpha=0.45, lw=0, label="genset")
    ax_p.plot(t, battery_kw, color="tab:green", lw=0.6, label="battery")
    ax_p.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_p, min(_bottom(motor_kw, battery_kw), 0.0), _top(motor_kw, genset_kw), 5.0)
    ax_p.set_ylabel("power on the DC bus [kW]")
    ax_p.legend(loc="upper right", fontsize=8, ncols=3)
    starts = result.summary.get("genset_starts", float("nan"))
    ax_p.set_title(_title(result, f"Genset and DC bus ({starts:.0f} genset starts)"))
    on = np.asarray(d["fuel_on"], dtype=float)
    ax_s.fill_between(t, on, 0.0, step="post", color="tab:orange", alpha=0.45, lw=0)
    ax_s.set_ylim(-0.08, 1.15)
    ax_s.set_yticks([0.0, 1.0])
    ax_s.set_ylabel("genset on [-]")
    for ax in (ax_p, ax_s):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_s, t)
    return save_figure(fig, path, dpi=_DPI)


def plot_engine_thermal(result: Result, path) -> Path:
    """The engine's warm-up: its temperature [°C] with the thermostat's opening and band, and
    beneath it the heat flows [kW] into the block and out through the radiator, to ambient and
    to the heater core, against time [s] (:mod:`hevsim.components.engine_thermal`)."""
    d = result.data
    t = d["time_s"]
    params = result.vehicle.engine_thermal
    fig = new_figure(10.0, 6.0)
    ax_t, ax_q = fig.subplots(2, 1, sharex=True, height_ratios=(1.3, 1.0))
    temp_c = np.asarray(d["engine_temperature_c"], dtype=float)
    ax_t.plot(t, temp_c, color="tab:red", lw=1.2, label="engine (block, coolant, oil)")
    opening = params.thermostat_opening_c
    ax_t.axhspan(
        opening,
        opening + params.thermostat_band_k,
        color="0.85",
        label=f"thermostat opening {opening:g} °C to fully open",
    )
    ambient_c = result.config.ambient.temperature_c
    ax_t.axhline(ambient_c, color="tab:blue", lw=0.8, ls="--", label=f"ambient {ambient_c:g} °C")
    warm = np.nonzero(temp_c >= opening)[0]
    if warm.size and warm[0] > 0:
        ax_t.axvline(t[warm[0]], color="0.4", lw=0.8, ls=":")
        ax_t.annotate(
            f" warm at {t[warm[0]]:.0f} s", (t[warm[0]], ambient_c), fontsize=8, va="bottom"
        )
    low = min(_bottom(temp_c), ambient_c)
    _headroom_ylim(ax_t, low - 2.0, opening + params.thermostat_band_k, 10.0)
    ax_t.set_ylabel("temperature [°C]")
    ax_t.legend(loc="upper right", fontsize=8, ncols=2)
    ax_t.set_title(_title(result, "Engine warm-up"))
    flows = (
        ("engine_heat_w", "into the block (gases, friction)", "tab:red", 1.0),
        ("radiator_heat_w", "radiator", "tab:blue", -1.0),
        ("engine_ambient_heat_w", "to ambient", "tab:green", -1.0),
        ("heater_core_heat_w", "heater core", "tab:purple", -1.0),
    )
    curves = []
    for key, label, color, sign in flows:
        q_kw = sign * np.asarray(d[key], dtype=float) / 1000.0
        curves.append(q_kw)
        ax_q.plot(t, q_kw, color=color, lw=0.7, label=label)
    ax_q.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_q, _bottom(*curves), _top(*curves), 1.0)
    ax_q.set_ylabel("heat flow, in + / out − [kW]")
    ax_q.legend(loc="upper right", fontsize=8, ncols=4)
    for ax in (ax_t, ax_q):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_q, t)
    return save_figure(fig, path, dpi=_DPI)


def _soc_varies(result: Result) -> bool:
    soc = result.data.get("soc")
    if soc is None:
        return False
    soc = np.asarray(soc, dtype=float)
    soc = soc[np.isfinite(soc)]
    return soc.size > 1 and float(np.ptp(soc)) > SOC_MIN_SWING


def _plot_soc(result: Result, path: Path) -> Path:
    d = result.data
    t = d["time_s"]
    soc_pct = 100.0 * np.asarray(d["soc"], dtype=float)
    fig = new_figure(10.0, 5.5)
    ax_s, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    ax_s.plot(t, soc_pct, color="tab:blue", lw=1.0, label="SOC")
    ax_s.axhline(soc_pct[0], color="0.45", lw=0.8, ls="--", label=f"initial {soc_pct[0]:.1f} %")
    ax_s.set_ylabel("state of charge [%]")
    low, high = _bottom(soc_pct), _top(soc_pct)
    pad = max(0.5, 0.1 * (high - low))
    _headroom_ylim(ax_s, low - pad, high + pad, 1.0)
    ax_s.legend(loc="upper right", fontsize=8, ncols=2)
    ax_s.set_title(_title(result, "Battery state of charge"))
    p_kw = np.asarray(d["battery_power_w"], dtype=float) / 1000.0
    ax_p.fill_between(
        t, p_kw, 0.0, where=p_kw >= 0.0, color="tab:red", alpha=0.4, lw=0, label="discharging"
    )
    ax_p.fill_between(
        t, p_kw, 0.0, where=p_kw < 0.0, color="tab:green", alpha=0.4, lw=0, label="charging"
    )
    ax_p.axhline(0.0, color="0.4", lw=0.5)
    _headroom_ylim(ax_p, min(_bottom(p_kw), 0.0), max(_top(p_kw), 0.0), 0.5)
    ax_p.set_ylabel("battery power [kW]")
    ax_p.legend(loc="upper right", fontsize=8, ncols=2)
    for ax in (ax_s, ax_p):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_p, t)
    return save_figure(fig, path, dpi=_DPI)


def _thermal_varies(result: Result) -> bool:
    """A run whose battery temperature or ambient moves, or whose climate control draws."""
    d = result.data
    moving = [d[k] for k in ("battery_temperature_c", "ambient_temperature_c") if k in d]
    climate = d.get("climate_power_w")
    return any(float(np.ptp(a)) > 0.01 for a in moving if a.size > 1) or (
        climate is not None and float(np.max(climate, initial=0.0)) > 0.0
    )


def _plot_thermal(result: Result, path: Path) -> Path:
    d = result.data
    t = d["time_s"]
    fig = new_figure(10.0, 5.5)
    ax_t, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    if "ambient_temperature_c" in d:  # a result saved before the ambient was logged has none
        ax_t.plot(t, d["ambient_temperature_c"], color="0.45", lw=1.0, ls="--", label="ambient")
    if "battery_temperature_c" in d:
        ax_t.plot(t, d["battery_temperature_c"], color="tab:red", lw=1.2, label="battery cells")
    ax_t.set_ylabel("temperature [°C]")
    ax_t.legend(loc="upper left", fontsize=8, ncols=2)
    ax_t.set_title(_title(result, "Temperatures and climate control"))
    climate_w = np.asarray(d.get("climate_power_w", np.zeros_like(t)), dtype=float)
    ax_p.plot(t, climate_w, color="tab:blue", lw=1.0)
    ax_p.set_ylabel("climate power [W]")
    _headroom_ylim(ax_p, 0.0, max(_top(climate_w), 0.0), 50.0)
    for ax in (ax_t, ax_p):
        ax.grid(True, alpha=0.3)
    _finish_time_axis(ax_p, t)
    return save_figure(fig, path, dpi=_DPI)


def plot_run(result: Result, out_dir: str | os.PathLike, prefix: str | None = None) -> list[Path]:
    """Write the figures of one run as PNGs into ``out_dir``.

    Parameters
    ----------
    result : Result
        From :func:`hevsim.simulate`.
    out_dir : str or os.PathLike
        Folder for the figures; created if missing; same-named figures are replaced atomically.
    prefix : str, optional
        Start of every file name; default ``f"{vehicle.name}_{cycle.name}"``. Characters other
        than letters, digits, ``.``, ``-`` and ``_`` become ``_``, so a name never leaves
        ``out_dir``.

    Returns
    -------
    list of pathlib.Path
        In this order:

        - ``{prefix}_speed.png``: reference and vehicle speed [km/h] against time [s] with the
          tolerance band (± ``summary["trace_tolerance_km_h"]``) shaded, and beneath it the speed
          error [km/h] with the tolerance lines and the time outside them marked;
        - ``{prefix}_engine.png``: engine speed and its target [rpm], engine (and ISA) torque
          [N·m], fuel rate [g/s] with fuel-cut spans shaded;
        - ``{prefix}_ratio.png``: IVT ratio and its command [-], clutch engagement and lock [-]
          (``{prefix}_gear.png`` instead for a stepped automatic: engaged gear and lock-up;
          ``{prefix}_lever.png`` for a power-split: the three shafts' speeds, MG1 and MG2 torque);
          ``{prefix}_genset.png`` for a series hybrid: motor, genset and battery power [kW]
          and the genset's on time);
        - ``{prefix}_operating_points.png``: the fuelled operating points over the engine's BSFC
          map (Fig. 4), binned, marker size and colour the time [s] spent in each bin
          (:func:`operating_point_weights`);
        - ``{prefix}_thermal.png``, only for a cold start (``initial_temperature_c`` set): the
          engine's temperature [°C] and heat flows [kW] (:func:`plot_engine_thermal`);
        (the engine, ratio, operating-point and thermal figures only for a vehicle with an
        engine)
        - ``{prefix}_soc.png``, only when the run has a ``soc`` channel that varies (a hybrid):
          SOC [%] and battery power [kW] against time [s];
        - ``{prefix}_thermal.png``, only when the battery's temperature or the ambient moves or
          the climate control draws: ambient and cell temperature [°C] and the climate power
          [W] against time [s] (docs/thermal.md).

    Raises
    ------
    TypeError
        If ``result`` is not a :class:`~hevsim.sim.result.Result`.

    References
    ----------
    Cho & Vaughan, Part I, §5.1 and Table 7 (speed error), Fig. 4, Fig. 11.
    """
    if not isinstance(result, Result):
        raise TypeError(f"result must be a hevsim Result, got {type(result).__name__}")
    if prefix is None:
        prefix = f"{result.vehicle.name}_{result.cycle.name}"
    prefix = safe_prefix(str(prefix))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    written = [_plot_speed(result, out / f"{prefix}_speed.png")]
    if "engine_speed_rad_s" in result.data:  # a battery-electric vehicle has no engine
        written += [
            _plot_engine(result, out / f"{prefix}_engine.png"),
        ]
        if "gear" in result.data:  # a stepped gearbox: its gear instead of the IVT ratio
            written.append(_plot_gear(result, out / f"{prefix}_gear.png"))
        elif "mg1_speed_rad_s" in result.data:  # a power-split: its lever instead
            written.append(_plot_lever(result, out / f"{prefix}_lever.png"))
        elif "generator_torque_n_m" in result.data:  # a series hybrid: its genset and bus
            written.append(_plot_genset(result, out / f"{prefix}_genset.png"))
        else:
            written.append(_plot_ratio(result, out / f"{prefix}_ratio.png"))
        speed, torque, seconds = operating_point_weights(result)
        points = (speed, torque, seconds) if seconds.size else None
        written.append(
            plot_bsfc_map(
                maps.engine_map(result.vehicle.engine),
                out / f"{prefix}_operating_points.png",
                operating_points=points,
                title=f"Engine operating points, {result.vehicle.name} on {result.cycle.name}",
                weight_label="time [s]",
            )
        )
        if result.config.initial_temperature_c is not None:
            written.append(plot_engine_thermal(result, out / f"{prefix}_thermal.png"))
    if _soc_varies(result):
        written.append(_plot_soc(result, out / f"{prefix}_soc.png"))
    if _thermal_varies(result):
        written.append(_plot_thermal(result, out / f"{prefix}_thermal.png"))
    return written
