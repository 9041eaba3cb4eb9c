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
from hevsim.controllers.optimal_kernels import (
    MODE_FUEL_CUT,
    MODE_FUELLED,
    MODE_OFF,
    wheel_output_torque,
)
from hevsim.optimal import OptimalSettings, optimal
from hevsim.optimal.dp import _steps
from hevsim.sim.pack import pack

CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def phases(vehicle, cycle):
    run = pack(vehicle, cycle, hevsim.SimulationConfig())
    t_u, v, v_mean, accel, sin_g, cos_g = _steps(cycle, 1.0)
    t_c = np.array(
        [
            wheel_output_torque(run.p, v_mean[k], accel[k], sin_g[k], cos_g[k])
            for k in range(len(v_mean))
        ]
    )
    phase = np.where(v_mean < 0.05, 0, np.where(t_c > 0.0, 1, 2))
    return t_u, phase


def per_step(t_u, time_s, signal):
    """Integral of a logged signal over each 1 s step of the bound."""
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (signal[1:] + signal[:-1]) * np.diff(time_s))))
    return np.diff(np.interp(t_u, time_s, cum))


def per_phase(t_u, phase, time_s, signal):
    """Integral of a logged signal over each 1 s step, summed per phase."""
    step = per_step(t_u, time_s, signal)
    return [float(step[phase == i].sum()) for i in range(3)]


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


def coast_by_bound_mode(t_u, phase, r, b):
    """Coast-and-brake fuel [g] on the steps where the bound stops the engine, fuels it or
    cuts its fuel, forward / bound: where the forward strategy spends what the bound does not."""
    step = per_step(t_u, np.asarray(r.time_s), np.asarray(r["fuel_rate_kg_s"]))
    mode = b["engine_mode"].astype(int)
    bound = b["fuel_rate_kg_s"]
    cells = []
    for m, label in ((MODE_OFF, "stopped"), (MODE_FUELLED, "fuelled"), (MODE_FUEL_CUT, "fuel cut")):
        q = (phase == 2) & (mode == m)
        cells.append(
            f"{label} {int(q.sum())} s: {1000 * step[q].sum():.1f} / {1000 * bound[q].sum():.1f}"
        )
    return "; ".join(cells)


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
            b = bound_of(r)
            wall = time.perf_counter() - started
            t_u, phase = phases(vehicle, cycle)
            fwd = per_phase(t_u, phase, r.time_s, np.asarray(r["fuel_rate_kg_s"]))
            bnd = [float(b["fuel_rate_kg_s"][phase == i].sum()) for i in range(3)]
            total_f, total_b = r.summary["fuel_kg"], b.summary["fuel_kg"]
            pairs = zip(fwd, bnd, strict=True)
            cells = " | ".join(f"{1000 * f:6.1f} / {1000 * g:6.1f}" for f, g in pairs)
            print(
                f"  {c:7s} {cells}   total {1000 * total_f:7.1f} / {1000 * total_b:7.1f} g "
                f"(+{100 * (total_f / total_b - 1):.1f} %), bound {wall:.2f} s"
            )
            if name == "hev":
                p = np.asarray(r["isa_electrical_power_w"])
                gen_f = per_phase(t_u, phase, r.time_s, np.minimum(p, 0.0))
                mot_f = per_phase(t_u, phase, r.time_s, np.maximum(p, 0.0))
                pb = b["isa_electrical_power_w"]
                gen_b = [float(np.minimum(pb, 0)[phase == i].sum()) for i in range(3)]
                mot_b = [float(np.maximum(pb, 0)[phase == i].sum()) for i in range(3)]
                kj = [-gen_f[1], -gen_b[1], -gen_f[2], -gen_b[2], mot_f[1], mot_b[1]]
                kj = [x / 1e3 for x in kj]
                print(
                    "          ISA generated [kJ] traction {:.0f} / {:.0f}, coast+brake "
                    "{:.0f} / {:.0f}; motoring [kJ] traction {:.0f} / {:.0f}".format(*kj)
                )
                print(
                    "          coast+brake fuel [g] where the bound's engine is "
                    + coast_by_bound_mode(t_u, phase, r, b)
                )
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
