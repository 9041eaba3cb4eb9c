"""The baseline's overrun fuel cut chosen by its bound: forward excess over the backward minimum
for each fuel-cut delay and lowest vehicle speed, and how often the fuel is cut (issue 13).

Run from the repository root::

    PYTHONPATH=src python benchmarks/fuel_cut_delay.py [--delays 0,0.1,0.25,0.5]
        [--speeds 4,6,8,10] [--rolling-resistance 0.0124]

For every pair of ``supervisor.fuel_cut_delay_s`` and ``fuel_cut_min_vehicle_speed_km_h``
it runs the baseline on the four paper cycles and prints its forward excess over the bound on
each (``hevsim.score``) and the largest, the value ``baseline.toml`` chose by. Then, at the
shipped lowest speed, FTP-75 logged at every 1 ms interval for each delay: the number of fuel
cuts, how many lasted under a second and how many of those the accelerator ended (the driver's
foot finding the pedal again: what a delay debounces). ``--rolling-resistance`` runs at another
coefficient (``baseline.toml`` quotes the grid at 0.0124, the value before the re-calibration
this choice led to). A benchmark of the strategy, not a timed test.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

SRC_DIR = Path(__file__).resolve().parents[1] / "src"
PAPER_CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def fuel_cuts(result) -> tuple[int, int, int]:
    """(fuel cuts, those under 1 s, those of them the accelerator ended) in a 1 ms log."""
    on = np.asarray(result["fuel_on"]) > 0.5
    accelerator = np.asarray(result["accelerator_pedal"])
    dt_s = float(result.time_s[1] - result.time_s[0])
    starts = np.flatnonzero(on[:-1] & ~on[1:]) + 1
    ends = np.flatnonzero(~on[:-1] & on[1:]) + 1
    short = by_pedal = 0
    for start in starts:
        later = ends[ends > start]
        if len(later) and (later[0] - start) * dt_s < 1.0:
            short += 1
            by_pedal += int(accelerator[later[0]] > 0.0)
    return len(starts), short, by_pedal


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delays", type=floats, default=floats("0,0.1,0.25,0.5"))
    parser.add_argument("--speeds", type=floats, default=floats("4,6,8,10"))
    parser.add_argument("--rolling-resistance", type=float, default=None)
    args = parser.parse_args(argv)
    sys.path.insert(0, str(SRC_DIR))
    warnings.simplefilter("ignore")
    import hevsim

    base = hevsim.load_vehicle("baseline")
    if args.rolling_resistance is not None:
        base = base.with_updates({"body.rolling_resistance_coefficient": args.rolling_resistance})
    crr = base.body.rolling_resistance_coefficient
    shipped_speed = base.supervisor.fuel_cut_min_vehicle_speed_km_h
    config = hevsim.SimulationConfig(on_trace_miss="ignore")
    print(f"baseline, rolling resistance {crr}: forward excess over the backward minimum [%]")
    print("delay [s]  lowest [km/h]   " + "  ".join(f"{c:>7s}" for c in PAPER_CYCLES) + "  largest")
    for delay in args.delays:
        for speed in args.speeds:
            vehicle = base.with_updates(
                {
                    "supervisor.fuel_cut_delay_s": delay,
                    "supervisor.fuel_cut_min_vehicle_speed_km_h": speed,
                }
            )
            runs = hevsim.simulate_many([(vehicle, c) for c in PAPER_CYCLES], config)
            excess = [100.0 * hevsim.score(r).excess for r in runs]
            cells = "  ".join(f"{e:7.2f}" for e in excess)
            print(f"{delay:9.2f}  {speed:13.1f}   {cells}  {max(excess):7.2f}", flush=True)
    print(f"\nFTP-75 at {shipped_speed:g} km/h, logged every 1 ms: fuel cuts per delay")
    full_log = hevsim.SimulationConfig(on_trace_miss="ignore", log_interval_s=None)
    for delay in args.delays:
        vehicle = base.with_updates({"supervisor.fuel_cut_delay_s": delay})
        result = hevsim.simulate(vehicle, "ftp75", full_log)
        cuts, short, by_pedal = fuel_cuts(result)
        print(
            f"  {delay:4.2f} s: {cuts} cuts, {short} under 1 s ({by_pedal} ended by the "
            f"accelerator), forward excess {100.0 * hevsim.score(result).excess:.2f} %",
            flush=True,
        )


if __name__ == "__main__":
    main()
