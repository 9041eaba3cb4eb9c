"""A vehicle-file setting on a grid, judged by the bound: each value's distance from the
dynamic-programming bound on the paper's four cycles (issue 13: "the only judge is the bound").

Run from the repository root, for example::

    PYTHONPATH=src python benchmarks/strategy_grid.py hev \\
        supervisor.engine_off_vehicle_speed_km_h 3 5 8 12

``--cycles`` judges on other cycles (the cycles a value was not chosen on, for example).
Prints one line per value: the forward run's fuel over its bound between the run's own start
and end SOC (``hevsim.score``) on NEDC / FTP-75 / HWFET / 10-15, the largest of the four, and
the peak speed error (Table 7's tolerance still has to hold). No SOC correction: the bound is
taken between the run's own SOC ends, which is the fair comparison of a strategy.
"""

from __future__ import annotations

import argparse

import hevsim

CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("vehicle", help="built-in name or TOML path")
    parser.add_argument("key", help="dotted vehicle-file key, e.g. supervisor.soc_target")
    parser.add_argument("values", nargs="+", type=float)
    parser.add_argument(
        "--cycles", nargs="+", default=list(CYCLES), help="default: the paper's four"
    )
    args = parser.parse_args()
    cycles = tuple(args.cycles)
    base = hevsim.load_vehicle(args.vehicle)
    config = hevsim.SimulationConfig(on_trace_miss="ignore", soc_correction="none")
    print(f"{args.key}: above the bound on {' / '.join(cycles)} [%], worst, peak speed error")
    for value in args.values:
        vehicle = base.with_updates({args.key: value})
        runs = hevsim.simulate_many([(vehicle, c) for c in cycles], config)
        excess = [100.0 * hevsim.score(r).excess for r in runs]
        peaks = [float(r.summary["speed_error_peak_km_h"]) for r in runs]
        print(
            f"  {value:g}: {' / '.join(f'{e:.2f}' for e in excess)}; worst {max(excess):.2f} %; "
            f"peak {' / '.join(f'{x:.2f}' for x in peaks)} km/h",
            flush=True,
        )


if __name__ == "__main__":
    main()
