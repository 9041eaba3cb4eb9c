"""Where the forward runs lose against the dynamic-programming bound on the same maps (issue 13):
fuel per phase of each cycle (standstill, traction, coast/brake: the sign of the wheel force
the cycle needs), and for the hybrid the ISA's electrical energy per phase, forward against
the bound, and the hybrid's coast-and-brake fuel on the steps where the bound stops the engine,
fuels it or cuts its fuel, and the hybrid against the bound that pays for its starts
(``OptimalSettings.paid_starts``). Prints one table per vehicle; run with
``python benchmarks/forward_excess.py``.
"""

from __future__ import annotations

import time

import numpy as np

import hevsim
from hevsim.controllers.optimal_kernels import MODE_OFF
from hevsim.optimal import OptimalSettings, optimal
from hevsim.optimal.score import step_integrals

CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def bound_of(run, settings=None):
    """The bound of a run's vehicle and cycle between the run's own start and end SOC."""
    return optimal(
        run.vehicle,
        run.cycle,
        initial_soc=run.summary.get("soc_initial"),
        final_soc=run.summary.get("soc_final"),
        settings=settings,
    )


def free_starts(b):
    """Engine starts of a bound's trace: stopped steps followed by running ones."""
    stopped = b["engine_mode"].astype(int) == MODE_OFF
    return int(np.sum(stopped[:-1] & ~stopped[1:]))


def isa_energy_per_phase(run, b, sign):
    """The ISA's electrical energy [J], generating (``sign`` -1) or motoring (+1), per phase of
    the cycle's demand, forward and bound."""
    t_u = np.asarray(b.time_s)
    p = np.asarray(run["isa_electrical_power_w"])
    p = np.minimum(p, 0.0) if sign < 0 else np.maximum(p, 0.0)
    fwd_step = step_integrals(run.time_s, p, t_u)
    pb = np.asarray(b["isa_electrical_power_w"])
    bnd_step = (np.minimum(pb, 0.0) if sign < 0 else np.maximum(pb, 0.0)) * np.diff(t_u)
    phase = np.asarray(b["demand_phase"])
    return [
        (float(fwd_step[phase == i].sum()), float(bnd_step[phase == i].sum())) for i in range(3)
    ]


def main() -> None:
    for name in ("baseline", "hev"):
        vehicle = hevsim.load_vehicle(name)
        print(
            f"\n{name}: fuel [g] per phase, forward / bound (standstill | traction | coast+brake)"
        )
        for c in CYCLES:
            cycle = hevsim.load_cycle(c)
            r = hevsim.simulate(vehicle, cycle)
            started = time.perf_counter()
            sc = hevsim.score(r, settings=OptimalSettings())
            wall = time.perf_counter() - started
            b = sc.optimal
            shares = sc.by_phase()
            total_f, total_b = sc.forward, sc.bound
            cells = " | ".join(
                f"{1000 * x.forward:6.1f} / {1000 * x.bound:6.1f}" for x in shares[:3]
            )
            print(
                f"  {c:7s} {cells}   total {1000 * total_f:7.1f} / {1000 * total_b:7.1f} g "
                f"(+{100 * (total_f / total_b - 1):.1f} %), bound {wall:.2f} s"
            )
            if name == "hev":
                gen = isa_energy_per_phase(r, b, -1)
                mot = isa_energy_per_phase(r, b, +1)
                kj = [-gen[1][0], -gen[1][1], -gen[2][0], -gen[2][1], mot[1][0], mot[1][1]]
                kj = [x / 1e3 for x in kj]
                print(
                    "          ISA generated [kJ] traction {:.0f} / {:.0f}, coast+brake "
                    "{:.0f} / {:.0f}; motoring [kJ] traction {:.0f} / {:.0f}".format(*kj)
                )
                split = "; ".join(
                    f"{x.phase.split(', ', 1)[1]} {x.seconds:.0f} s: "
                    f"{1000 * x.forward:.1f} / {1000 * x.bound:.1f}"
                    for x in shares[3:]
                )
                print(f"          coast+brake fuel [g] where {split}")
                started = time.perf_counter()
                paid = bound_of(r, OptimalSettings(paid_starts=True))
                ps = paid.summary
                print(
                    f"          starts paid ({ps['engine_start_energy_j']:.0f} J each): bound "
                    f"{1000 * ps['fuel_kg']:.1f} g, {ps['engine_starts']} starts against "
                    f"{free_starts(b)} free; forward +{100 * (total_f / ps['fuel_kg'] - 1):.1f} "
                    f"% above it; {time.perf_counter() - started:.2f} s"
                )


if __name__ == "__main__":
    main()
