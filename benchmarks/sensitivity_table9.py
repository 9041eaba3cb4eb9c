"""Sensitivity of Table 9's improvement to each assumed value, one at a time.

Run from the repository root::

    PYTHONPATH=src python benchmarks/sensitivity_table9.py [--cycles nedc ftp75 hwfet jp1015]
        [--markdown]

For every value the vehicle files mark "assumed" (and the driver's coast band, ours), the
baseline and the hybrid are run on the paper's cycles with the value at the low and at the high
end of its stated plausible range, the other values as shipped. The improvement is the
hybrid's SOC-corrected fuel economy (SAE J1711 regression) over the baseline's, in per cent;
a value the baseline does not have (battery, ISA, DC/DC, hybrid supervisor) leaves the
baseline as shipped. Prints one JSON document (``--markdown`` adds the README's table): the
nominal improvement per cycle and, per value, the improvement at each end and its change in
points. Nothing here is fitted; the ranges are the files' own.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

SRC_DIR = Path(__file__).resolve().parents[1] / "src"

#: key path -> (low, high, which vehicles have it, the range's reason)
RANGES = {
    "engine.closed_throttle_manifold_pressure_bar": (
        0.20,
        0.40,
        ("baseline", "hev"),
        "overrun manifold pressure of a warm SI engine",
    ),
    "body.rolling_radius_factor": (0.955, 0.975, ("baseline", "hev"), "tyre deflection"),
    "driver.coast_band": (0.05, 0.20, ("baseline", "hev"), "ours: half and twice"),
    "battery.coulombic_efficiency": (0.85, 0.95, ("hev",), "ADVISOR 0.905 +- a rate effect"),
    "supervisor.regen_min_vehicle_speed_km_h": (3.0, 10.0, ("hev",), "blending cut-out"),
    "supervisor.engine_off_vehicle_speed_km_h": (1.0, 8.0, ("hev",), "bound's tie .. old value"),
    "supervisor.fuel_cut_speed_rpm": (1100.0, 2500.0, ("hev",), "the baseline's .. grid's top"),
    "accessory.dc_dc_efficiency": (0.85, 0.95, ("hev",), "1-2 kW 12 V converters"),
    "isa.no_load_inverter_w": (0.0, 151.0, ("hev",), "gates off .. fitted inverter constant"),
}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", nargs="+", default=["nedc", "ftp75", "hwfet", "jp1015"])
    parser.add_argument("--markdown", action="store_true", help="also print the README table")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(SRC_DIR))
    from rich.console import Console
    from rich.progress import track

    import hevsim
    from hevsim.sim import SimulationConfig

    config = SimulationConfig(log_interval_s=1.0, on_trace_miss="ignore")
    nominal = {name: hevsim.load_vehicle(name) for name in ("baseline", "hev")}

    def economy(vehicle) -> dict[str, float]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            runs = hevsim.simulate_many([(vehicle, c) for c in args.cycles], config)
        key = "fuel_economy_corrected_km_per_l"
        return {
            c: r.summary.get(key, r.summary["fuel_economy_km_per_l"])
            for c, r in zip(args.cycles, runs, strict=True)
        }

    def gain(base: dict, hev: dict) -> dict[str, float]:
        return {c: 100.0 * (hev[c] / base[c] - 1.0) for c in args.cycles}

    err = Console(stderr=True)
    base0, hev0 = economy(nominal["baseline"]), economy(nominal["hev"])
    gain0 = gain(base0, hev0)
    jobs = [(key, end) for key in RANGES for end in (0, 1)]
    out: dict = {"cycles": args.cycles, "nominal_improvement_percent": gain0, "values": {}}
    for key, end in track(jobs, description="one value at a time", console=err):
        low_high = RANGES[key]
        value = low_high[end]
        vehicles = {
            name: v.with_updates({key: value}) if name in low_high[2] else v
            for name, v in nominal.items()
        }
        base = economy(vehicles["baseline"]) if "baseline" in low_high[2] else base0
        g = gain(base, economy(vehicles["hev"]))
        entry = out["values"].setdefault(
            key,
            {
                "nominal": _get(nominal["hev"], key),
                "range": list(low_high[:2]),
                "reason": low_high[3],
            },
        )
        entry["low" if end == 0 else "high"] = {
            "value": value,
            "improvement_percent": g,
            "change_points": {c: g[c] - gain0[c] for c in args.cycles},
        }
    print(json.dumps(out, indent=1))
    if args.markdown:
        print(markdown(out))
    return out


def _get(vehicle, key: str) -> float:
    obj = vehicle
    for part in key.split("."):
        obj = getattr(obj, part)
    return float(obj)


def markdown(out: dict) -> str:
    """The README's table: change of the improvement [points] at each end of the range."""
    cycles = out["cycles"]
    head = "| value (shipped; range) | " + " | ".join(cycles) + " |"
    rows = [head, "| --- |" + " --- |" * len(cycles)]
    rows.append(
        "| improvement as shipped | "
        + " | ".join(f"{out['nominal_improvement_percent'][c]:+.1f} %" for c in cycles)
        + " |"
    )
    for key, e in out["values"].items():
        lo, hi = e["low"], e["high"]
        cells = [f"{lo['change_points'][c]:+.2f} / {hi['change_points'][c]:+.2f}" for c in cycles]
        label = f"`{key}` ({e['nominal']:g}; {lo['value']:g} / {hi['value']:g})"
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


if __name__ == "__main__":
    main()
