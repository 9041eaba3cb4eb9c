"""What the on-disk table cache saves a new process (issue "Speed", item 7): the time to pack a
vehicle (its maps and strategy tables) in a fresh interpreter with the cache off, empty and
filled. Run from the repository root::

    PYTHONPATH=src python benchmarks/bench_table_cache.py [--vehicles hev prius note_epower]
        [--rounds 3]

Prints one JSON document: per vehicle the median pack time [s] of each state over the rounds,
each in its own process (the kernels' machine code is loaded from numba's cache in all three,
so the difference is the tables). A benchmark, never a timed test (STYLE.md).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

SRC_DIR = Path(__file__).resolve().parents[1] / "src"

CHILD = """
import time, hevsim
from hevsim.sim.pack import pack
vehicle, cycle = hevsim.load_vehicle({vehicle!r}), hevsim.load_cycle("ftp75")
start = time.perf_counter()
pack(vehicle, cycle, hevsim.SimulationConfig())
print(time.perf_counter() - start)
"""


def pack_time_s(vehicle: str, cache: str) -> float:
    env = {**os.environ, "HEVSIM_TABLE_CACHE": cache}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(SRC_DIR), env.get("PYTHONPATH")]))
    out = subprocess.run(
        [sys.executable, "-c", CHILD.format(vehicle=vehicle)],
        capture_output=True, text=True, env=env, check=True,
    )  # fmt: skip
    return float(out.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    vehicles = ["hev", "baseline", "prius", "note_epower"]
    parser.add_argument("--vehicles", nargs="+", default=vehicles)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    pack_time_s(args.vehicles[0], "off")  # compile or load the kernels once, outside the timing
    out: dict = {}
    for vehicle in args.vehicles:
        times: dict[str, list[float]] = {"off": [], "empty": [], "filled": []}
        for _ in range(args.rounds):
            with tempfile.TemporaryDirectory() as folder:
                times["off"].append(pack_time_s(vehicle, "off"))
                times["empty"].append(pack_time_s(vehicle, folder))
                times["filled"].append(pack_time_s(vehicle, folder))
        out[vehicle] = {k: round(statistics.median(v), 3) for k, v in times.items()}
        print(vehicle, out[vehicle], file=sys.stderr, flush=True)
    print(json.dumps({"pack_time_s": out}, indent=2))


if __name__ == "__main__":
    main()
