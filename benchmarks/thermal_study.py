"""The paper's HEV (and the baseline beside it) cold and hot: FTP-75 from a -7 °C soak, FTP-75
from a 25 °C soak, SC03 at 35 °C warm, and the warm FTP-75 of the paper's Table 9.

Run from the repository root::

    PYTHONPATH=src python benchmarks/thermal_study.py [--vehicles hev baseline]
        [--markdown docs/thermal_study.md] [--figure docs/img/thermal_study.png]

Cases (issue 17):

* ``ftp75 -7 C cold, heater``: the EPA's cold FTP (40 CFR 86 subpart C, 20 °F): soaked and
  driven at -7 °C, the cabin heater on (its heat from the coolant).
* ``ftp75 25 C cold``: the FTP's own cold start, soaked and driven at 25 °C (20-30 °C, 40 CFR
  86.130-78), climate control off as in the test.
* ``sc03 35 C hot, AC, sun``: the SC03 air-conditioning test, driven warm at 35 °C (95 °F) with
  the air conditioning on under an 850 W/m^2 solar load (40 CFR 86.161-00).
* ``ftp75 warm``: the warm start at the default ambient, as every run before issue 17.

The climate control of a case is set through the vehicle's ``[cabin]`` (off in the vehicle
files, as in the FTP and the HWFET). The time to warm needs an engine temperature channel and
the climate power a climate channel, both found by name in the log.

Prints the table (markdown) and what was applied; writes it and the figure (fuel economy by
case; the engine temperature traces where logged).
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from pathlib import Path

SRC_DIR = Path(__file__).resolve().parents[1] / "src"

#: (label, cycle, start temperature [°C] or None for warm, ambient temperature [°C] or None,
#: the vehicle's [cabin] for the case or None for the file's own: the -7 °C test runs the
#: heater, SC03 the air conditioning under 850 W/m^2, the FTP and HWFET neither)
CASES = (
    ("ftp75 -7 C cold, heater", "ftp75", -7.0, -7.0, {"climate_control": True}),
    ("ftp75 25 C cold", "ftp75", 25.0, 25.0, None),
    (
        "sc03 35 C hot, AC, sun",
        "sc03",
        None,
        35.0,
        {"climate_control": True, "solar_irradiance_w_m2": 850.0},
    ),
    ("ftp75 warm", "ftp75", None, None, None),
)
WARM_C = 70.0  # engine "warm": the usual idle-stop enable and end of warm-up enrichment
ENGINE_TEMP = re.compile(r"^engine_temperature_c$")  # the lumped block, coolant and oil [°C]
CLIMATE_POWER = re.compile(r"^climate_power_w$")  # the climate control's draw (AC, blower)
HEATER_CORE = re.compile(r"^heater_core_heat_w$")  # the cabin's heat drawn from the coolant
ENGINE_STOPPED_RAD_S = 10.0  # below this the engine is not turning (idle is about 70 rad/s)
AT_REST_M_S = 0.1


def channel(data: dict, pattern: re.Pattern) -> str | None:
    """The first log channel whose name matches ``pattern``."""
    return next((k for k in data if pattern.search(k)), None)


def case_figures(result) -> dict:
    """One run's row: fuel economy (SOC-corrected for a hybrid), bag 1 fuel and bag 1 / bag 3
    of an FTP-75, time to warm, idle-stop time, accessory and climate power."""
    import numpy as np

    from hevsim.validation.epa import SLOPE_KEY, bag_mpg, run_figures

    s, d = result.summary, result.data
    hybrid = SLOPE_KEY in s
    km_per_l = s["fuel_economy_corrected_km_per_l"] if hybrid else s["fuel_economy_km_per_l"]
    row = {"km_per_l": float(km_per_l), "corrected": hybrid}
    figures = run_figures(result)
    if result.cycle.name == "ftp75":
        row["bag1_fuel_l"] = figures["bag1_fuel_l"]
        row["bag1_bag3"] = bag_mpg(figures, "bag1") / bag_mpg(figures, "bag3")
    t = d["time_s"]
    dt = np.gradient(t)
    stopped = (d["vehicle_speed_m_s"] < AT_REST_M_S) & (
        d["engine_speed_rad_s"] < ENGINE_STOPPED_RAD_S
    )
    row["idle_stop_s"] = float(np.sum(dt[stopped]))
    row["accessory_w"] = float(result.audit["accessory_j"]) / float(s["duration_s"])
    name = channel(d, ENGINE_TEMP)
    if name is not None:
        temp = d[name]
        warm = np.flatnonzero(temp >= WARM_C)
        row["engine_temp_channel"] = name
        row["time_to_warm_s"] = float(t[warm[0]]) if warm.size else float("inf")
        row["engine_temp_end_c"] = float(temp[-1])
    name = channel(d, CLIMATE_POWER)
    if name is not None:
        row["climate_w"] = float(np.mean(d[name]))
    name = channel(d, HEATER_CORE)
    if name is not None:
        row["heater_core_w"] = float(np.mean(d[name]))
    return row


def run_cases(vehicles: list[str], progress: bool = True) -> tuple[list[dict], list[str], dict]:
    """Every vehicle x case; the rows, the notes, and the runs' logs for the figure."""
    import hevsim
    from hevsim.sim import SimulationConfig

    config = SimulationConfig(on_trace_miss="ignore", soc_correction="regression")
    rows, notes, traces = [], [], {}
    jobs = [(v, case) for v in vehicles for case in CASES]
    if progress:
        from rich.progress import track

        jobs = track(jobs, description="thermal study", console=None, transient=True)
    for vehicle, (label, cycle, start_c, ambient_c, cabin) in jobs:
        ambient = None if ambient_c is None else {"temperature_c": ambient_c}
        the_vehicle = hevsim.load_vehicle(vehicle)
        if cabin is not None:
            the_vehicle = the_vehicle.with_updates({"cabin": cabin})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = hevsim.simulate(
                the_vehicle, cycle, config, initial_temperature=start_c, ambient=ambient
            )
        row = {"vehicle": vehicle, "case": label} | case_figures(result)
        if result.warnings:
            row["note"] = "; ".join(result.warnings)[:120]
        rows.append(row)
        name = row.get("engine_temp_channel")
        if name is not None:
            traces[(vehicle, label)] = (result.data["time_s"], result.data[name])
    if not any("engine_temp_channel" in r for r in rows):
        notes.append(
            "no engine temperature channel in the log: the engine thermal model is not in this "
            "build, so a cold start runs as a warm one (time to warm: -)"
        )
    if not any("climate_w" in r for r in rows):
        notes.append("no climate power channel in the log: cabin climate loads not modelled")
    return rows, notes, traces


def _cell(row: dict, key: str, fmt: str) -> str:
    value = row.get(key)
    if value is None:
        return "-"
    if value == float("inf"):
        return "not warm"
    return format(value, fmt)


def markdown(rows: list[dict], notes: list[str]) -> str:
    lines = [
        "| vehicle | case | fuel economy [km/L] | bag 1 fuel [L] | bag 1 / bag 3 |"
        " time to warm [s] | idle stop [s] | accessory [W] | climate [W] | heater core [W] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        fe = f"{r['km_per_l']:.2f}" + (" (SOC-corr.)" if r["corrected"] else "")
        cells = [
            fe,
            _cell(r, "bag1_fuel_l", ".3f"),
            _cell(r, "bag1_bag3", ".3f"),
            _cell(r, "time_to_warm_s", ".0f"),
            _cell(r, "idle_stop_s", ".0f"),
            _cell(r, "accessory_w", ".0f"),
            _cell(r, "climate_w", ".0f"),
            _cell(r, "heater_core_w", ".0f"),
        ]
        lines.append(f"| {r['vehicle']} | {r['case']} | " + " | ".join(cells) + " |")
    lines += [""] + [f"- {n}" for n in notes]
    lines += [
        f"- time to warm: first time the engine temperature reaches {WARM_C:g} °C",
        "- accessory: the audit's accessory energy over the run (the 1 kW accessory and the "
        "climate control's draw); climate: the climate control's electrical or belt power "
        "(compressor, blower); heater core: the cabin's heat taken from the coolant (all means "
        "over the run)",
    ]
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], traces: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from hevsim.fileio import atomic_output

    vehicles = list(dict.fromkeys(r["vehicle"] for r in rows))
    labels = [c[0] for c in CASES]
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(12, 4.4))
    width = 0.8 / len(vehicles)
    for i, v in enumerate(vehicles):
        by_case = {r["case"]: r["km_per_l"] for r in rows if r["vehicle"] == v}
        x = np.arange(len(labels)) + (i - (len(vehicles) - 1) / 2) * width
        bars = ax.bar(x, [by_case.get(c, np.nan) for c in labels], width, label=v)
        ax.bar_label(bars, fmt="%.1f", fontsize=7)
    ax.set_xticks(np.arange(len(labels)), labels, rotation=15)
    ax.set(ylabel="fuel economy [km/L] (HEV SOC-corrected)", title="fuel economy by case")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    if traces:
        for (v, label), (t, temp) in traces.items():
            ax_t.plot(t, temp, lw=1.0, label=f"{v}, {label}")
        ax_t.axhline(WARM_C, color="0.5", lw=0.8, ls="--")
        ax_t.set(xlabel="time [s]", ylabel="engine temperature [°C]", title="engine warm-up")
        ax_t.legend(fontsize=7)
        ax_t.grid(alpha=0.3)
    else:
        ax_t.axis("off")
        ax_t.text(
            0.5,
            0.5,
            "no engine temperature in the log\n(engine thermal model not in this build)",
            ha="center",
            va="center",
        )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", nargs="+", default=["hev", "baseline"])
    parser.add_argument("--markdown", type=Path, default=None, help="also write the table here")
    parser.add_argument("--figure", type=Path, default=Path("thermal_study.png"))
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(SRC_DIR))
    rows, notes, traces = run_cases(args.vehicles, progress=not args.no_progress)
    text = markdown(rows, notes)
    print(text, end="")
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text, encoding="utf-8")
        print(f"wrote {args.markdown}")
    print(f"wrote {plot(rows, traces, args.figure)}")
    return rows


if __name__ == "__main__":
    main()
