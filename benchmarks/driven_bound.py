"""The bound on the speed a forward run actually drove, beside the bound on the cycle: what the
driver's speed error costs, apart from the strategy (README, "The driver's speed error costs
nothing the bound can see").

For the baseline and the HEV on the paper's four cycles: the forward run (0.1 s log), its
vehicle speed resampled at the bound's 1 s and taken as standstill below ``--standstill``
(a creeping speed of a few cm/s keeps a P1's engine running in the bound), the bound on that
trace and on the cycle between the run's own start and end SOC, and the forward fuel's
distance from each. Prints one line per run; run with ``python benchmarks/driven_bound.py``.
"""

from __future__ import annotations

import argparse

import numpy as np

import hevsim
from hevsim.optimal import optimal

CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def driven_cycle(run, name: str, standstill_m_s: float) -> hevsim.DriveCycle:
    """The run's vehicle speed as a 1 s drive cycle."""
    t = np.asarray(run.time_s)
    v = np.maximum(np.asarray(run["vehicle_speed_m_s"]), 0.0)
    t_u = np.arange(0.0, t[-1] + 1e-9, 1.0)
    v_u = np.interp(t_u, t, v)
    v_u[v_u < standstill_m_s] = 0.0
    return hevsim.DriveCycle(time_s=t_u, speed_m_s=v_u, name=name, source="a forward run")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--standstill", type=float, default=0.3, help="[m/s] (default 0.3)")
    parser.add_argument("--vehicles", nargs="+", default=["baseline", "hev"])
    args = parser.parse_args()
    for name in args.vehicles:
        vehicle = hevsim.load_vehicle(name)
        for c in CYCLES:
            cycle = hevsim.load_cycle(c)
            run = hevsim.simulate(vehicle, cycle, {"soc_correction": "none"})
            ends = {}
            if "soc_initial" in run.summary:
                ends = {"initial_soc": run.summary["soc_initial"],
                        "final_soc": run.summary["soc_final"]}  # fmt: skip
            on_cycle = optimal(vehicle, cycle, **ends).summary["fuel_kg"]
            driven = driven_cycle(run, f"{c} as driven", args.standstill)
            on_driven = optimal(vehicle, driven, **ends).summary["fuel_kg"]
            forward = run.summary["fuel_kg"]
            print(
                f"{name:8s} {c:7s} forward {1000 * forward:7.1f} g | bound on the cycle "
                f"{1000 * on_cycle:7.1f} g, on the driven speed {1000 * on_driven:7.1f} g "
                f"({100 * (on_driven / on_cycle - 1):+.2f} %) | forward above them "
                f"{100 * (forward / on_cycle - 1):.2f} / {100 * (forward / on_driven - 1):.2f} %",
                flush=True,
            )


if __name__ == "__main__":
    main()
