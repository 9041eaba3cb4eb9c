"""How much of a forward run's traction fuel is its engine's operating point (issue 13 item 6):
the fuel each logged sample burnt against the least fuel at which the same engine could have
delivered the same brake power (any speed from idle to its top, torque within full load; the
IVT's ratio range and losses left out), summed over the cycle's traction seconds and split by
the car's acceleration. Beside it the bound's traction fuel (its ``demand_phase``).

Run from the repository root::

    PYTHONPATH=src python benchmarks/operating_points.py [--vehicle baseline] [CYCLE ...]

A diagnosis, not a timing: the figures do not depend on the machine.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import hevsim
from hevsim.controllers.power_split_tables import least_fuel_at_power
from hevsim.optimal import optimal
from hevsim.sim.maps import engine_map

CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")
#: |acceleration| [m/s2] below which a traction sample counts as cruising
CRUISE_M_S2 = 0.2
#: engine speeds tried for the best point of each sample's power
N_SPEEDS = 200


def report(vehicle_name: str, cycle_name: str) -> None:
    vehicle = hevsim.load_vehicle(vehicle_name)
    cycle = hevsim.load_cycle(cycle_name)
    config = hevsim.SimulationConfig(
        on_trace_miss="ignore", soc_correction="none", log_interval_s=0.01
    )
    run = hevsim.simulate(vehicle, cycle, config)
    bound = optimal(
        vehicle,
        cycle,
        initial_soc=run.summary.get("soc_initial"),
        final_soc=run.summary.get("soc_final"),
    )
    t_u, phase = np.asarray(bound.time_s), np.asarray(bound["demand_phase"])
    time_s = np.asarray(run.time_s)
    step = np.clip(np.searchsorted(t_u, time_s, side="right") - 1, 0, len(phase) - 1)
    dt = np.gradient(time_s)
    w = np.asarray(run["engine_speed_rad_s"])
    fuel_rate = np.asarray(run["fuel_rate_kg_s"])
    power_w = np.maximum(w * np.asarray(run["engine_torque_n_m"]), 0.0)
    accel = np.gradient(np.asarray(run["vehicle_speed_m_s"]), time_s)
    best_rate, best_w = least_fuel_at_power(engine_map(vehicle.engine), power_w, N_SPEEDS)
    traction = (phase[step] == 1) & (np.asarray(run["fuel_on"]) > 0.5)
    bound_traction_g = 1e3 * float(np.asarray(bound["fuel_rate_kg_s"])[phase == 1].sum())
    forward_g = 1e3 * np.sum(fuel_rate[traction] * dt[traction])
    best_g = 1e3 * np.sum(best_rate[traction] * dt[traction])
    print(
        f"{vehicle_name} {cycle_name}: traction fuel forward {forward_g:.1f} g, at the best point"
        f" for the same engine power {best_g:.1f} g (+{100 * (forward_g / best_g - 1):.1f} %),"
        f" the bound {bound_traction_g:.1f} g"
    )
    excess_g = 1e3 * (fuel_rate - best_rate) * dt
    rpm = 30.0 / np.pi
    for label, part in (
        ("accelerating", traction & (accel > CRUISE_M_S2)),
        ("cruising", traction & (np.abs(accel) <= CRUISE_M_S2)),
        ("decelerating", traction & (accel < -CRUISE_M_S2)),
    ):
        if not part.any():
            continue
        print(
            f"  {label:12s} {dt[part].sum():6.0f} s  off its best point"
            f" {excess_g[part].sum():5.1f} g"
            f"  engine {w[part].mean() * rpm:5.0f} rpm, best {best_w[part].mean() * rpm:5.0f} rpm,"
            f" {power_w[part].mean() / 1e3:5.1f} kW"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cycles", nargs="*", default=list(CYCLES))
    parser.add_argument("--vehicle", default="baseline")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    for cycle in args.cycles:
        report(args.vehicle, cycle)


if __name__ == "__main__":
    main()
