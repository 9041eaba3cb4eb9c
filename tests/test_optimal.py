"""The dynamic-programming bound (issue 13, item 1): checked against brute force and an
independent numpy calculation on the maps, refined grids, the final-SOC constraint, and as a
lower bound of the forward runs."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

import hevsim
from conftest import make_cycle
from hevsim.controllers.optimal_kernels import dp_backward
from hevsim.controllers.tables import uniform_interp2
from hevsim.optimal import OptimalSettings, optimal
from hevsim.sim.maps import engine_map, ivt_map


def test_dp_recursion_equals_brute_force():
    """On a synthetic problem where every control moves the SOC by whole nodes (so reading the
    cost-to-go between nodes is exact), the recursion's optimum is the best of all 5^6 control
    sequences."""
    rng = np.random.default_rng(13)
    n_steps, n_p, n_soc = 6, 5, 9
    ds = 0.01
    fuel = rng.uniform(0.1, 1.0, (n_steps, n_p))
    fuel[2, 4] = np.inf  # one infeasible control
    moves = np.array([-2, -1, 0, 1, 2])
    dsoc = np.tile(moves * ds, (n_soc, 1)).astype(float)
    i_start = i_end = 4
    cost = np.full((n_steps + 1, n_soc), np.inf)
    cost[n_steps, i_end:] = 0.0
    dp_backward(fuel, dsoc, 0.5, ds, 1.0, cost)
    best = np.inf
    for seq in itertools.product(range(n_p), repeat=n_steps):
        i = i_start
        total = 0.0
        for k, n in enumerate(seq):
            i += moves[n]
            if not 0 <= i < n_soc:
                total = np.inf
                break
            total += fuel[k, n]
        if i >= i_end:
            best = min(best, total)
    assert np.isfinite(best)
    assert cost[0, i_start] == pytest.approx(best, rel=1e-12)


def test_conventional_cruise_equals_independent_least_fuel():
    """At constant speed the baseline's bound is the least fuel over engine speed of the power
    the road load needs; recomputed here in numpy from the map objects (not the packed tables),
    on a finer engine-speed grid."""
    vehicle = hevsim.load_vehicle("baseline")
    v_m_s = 60.0 / 3.6
    cycle = make_cycle((0.0, 30.0), (60.0, 60.0), "cruise60")
    bound = optimal(vehicle, cycle)
    rate = bound["fuel_rate_kg_s"][5]

    body = vehicle.body
    em = engine_map(vehicle.engine)
    im = ivt_map(vehicle.ivt)
    force = vehicle.test_mass_kg * body.gravity_m_s2 * body.rolling_resistance_coefficient + (
        0.5 * body.air_density_kg_m3 * body.drag_coefficient * body.frontal_area_m2 * v_m_s**2
    )
    k = vehicle.ivt.final_drive_ratio / body.wheel_radius_m
    t_out = force / (k * vehicle.ivt.final_drive_efficiency)
    w = np.linspace(em.idle_speed_rad_s, em.max_speed_rad_s, 4000)
    ratio = k * v_m_s / w
    ok = ratio <= vehicle.ivt.ratio_max
    t_max = np.interp(ratio, im.ratio_grid, im.max_output_torque_n_m)
    loss = uniform_interp2(
        im.loss_torque_n_m, im.ratio_grid, im.normalised_torque_grid, ratio, t_out / t_max
    )
    t_engine = ratio * t_out + loss + vehicle.accessory.power_w / w
    fuel = uniform_interp2(em.fuel_rate_kg_s, em.speed_grid_rad_s, em.torque_grid_n_m, w, t_engine)
    best = fuel[ok].min()
    assert rate >= best * (1 - 1e-9)
    assert rate == pytest.approx(best, rel=3e-3)


@pytest.fixture(scope="module")
def hev():
    return hevsim.load_vehicle("hev")


def test_charge_sustaining_and_chosen_final_soc(hev):
    cs = optimal(hev, "jp1015")
    s = cs.summary
    assert s["soc_initial"] == pytest.approx(hev.initial_soc)
    # ends at the initial SOC: at or above it, by less than one grid step
    assert 0.0 <= s["soc_final"] - s["soc_initial"] < 0.0005
    lower = optimal(hev, "jp1015", final_soc=hev.initial_soc - 0.02)
    assert 0.0 <= lower.summary["soc_final"] - (hev.initial_soc - 0.02) < 0.0005
    # ending lower leaves charge to spend: less fuel
    assert lower.summary["fuel_kg"] < s["fuel_kg"]
    # the trace is the cost: its steps add up to the recursion's optimum
    assert s["fuel_kg"] == pytest.approx(s["dp_fuel_kg"], rel=2e-3)
    soc = cs["soc"]
    assert np.all((soc >= hev.battery.soc_min) & (soc <= hev.battery.soc_max))


def test_soc_grid_converges(hev):
    """Halving the SOC step changes the fuel by < 0.2 % (issue 13 acceptance)."""
    coarse = optimal(hev, "jp1015", settings=OptimalSettings(soc_step=0.0005))
    fine = optimal(hev, "jp1015", settings=OptimalSettings(soc_step=0.00025))
    assert abs(fine.summary["fuel_kg"] / coarse.summary["fuel_kg"] - 1.0) < 0.002


def test_hybrid_bound_below_its_baseline_bound_in_town(hev):
    """Idle stop and regeneration: the hybrid's least fuel is below the baseline's on 10-15."""
    assert (
        optimal(hev, "jp1015").summary["fuel_kg"] < optimal("baseline", "jp1015").summary["fuel_kg"]
    )


def test_unsupported_final_soc_is_refused(hev):
    with pytest.raises(hevsim.errors.ConfigurationError, match="final_soc"):
        optimal(hev, "jp1015", final_soc=0.99)


def test_result_saves_and_plots(hev, tmp_path):
    from hevsim.reports.optimal_plot import plot_optimal

    bound = optimal(hev, make_cycle((0, 10, 30, 40, 50), (0, 40, 40, 0, 0), "tiny"))
    csv = bound.save(tmp_path / "dp.csv")
    import pandas as pd

    df = pd.read_csv(csv)
    assert len(df) == len(bound.time_s)
    assert {"soc", "engine_mode", "isa_torque_n_m"} <= set(df.columns)
    assert bound.save(tmp_path / "dp.npz").stat().st_size > 0
    assert plot_optimal(bound, tmp_path / "dp.png").stat().st_size > 10_000
    labels = [row[0] for row in bound.summary_rows()]
    assert "fuel, least possible" in labels


@pytest.mark.slow
@pytest.mark.parametrize("cycle", ("nedc", "ftp75", "hwfet", "jp1015"))
def test_bound_below_forward_hybrid(paper_runs, cycle):
    """The bound is a lower bound of the forward hybrid with the built-in strategy (same maps,
    same initial and final SOC)."""
    result = paper_runs[("hev", cycle)]
    assert "forward_excess" not in result.summary
    sc = hevsim.score(result)
    assert 0.0 < sc.excess < 0.25, sc.label
    assert "forward_excess" not in result.summary  # unless asked to record it


def test_replay_follows_the_trace_and_burns_at_least_the_bound(hev, short_cycle):
    """The bound's schedule replayed through the forward plant (step interface): the car
    follows the cycle, and no forward run beats the bound between the same SOCs."""
    from hevsim.optimal.replay import OptimalReplay

    bound = optimal(hev, short_cycle)
    result = hevsim.simulate(hev, short_cycle, controller=OptimalReplay(bound))
    assert result.summary["speed_error_peak_km_h"] < 2.0
    sc = hevsim.score(result)
    assert sc.excess > 0.0
    # the schedule is followed: the engine is stopped at the start, as the bound has it
    assert bound["engine_mode"][0] == 0
    assert result["engine_speed_rad_s"][int(2.0 / 0.1)] < 1.0


def test_replay_refuses_a_bound_without_soc():
    from hevsim.optimal.replay import OptimalReplay

    with pytest.raises(ValueError, match="hybrid"):
        OptimalReplay(optimal("baseline", make_cycle((0, 20), (30, 30), "c")))


_INTERPRETED_DP = """
import json, sys
import hevsim
from hevsim.optimal import OptimalSettings, optimal
t, v, kw = json.loads(sys.argv[1])
cycle = hevsim.DriveCycle(time_s=t, speed_m_s=[x / 3.6 for x in v], name="tiny", source="test")
s = optimal("hev", cycle, settings=OptimalSettings(**kw)).summary
print(json.dumps({"fuel_kg": s["fuel_kg"], "soc_final": s["soc_final"]}))
"""


def test_compiled_and_interpreted_bound_agree(hev):
    """The kernels run as plain Python under NUMBA_DISABLE_JIT=1 and give the same bound."""
    import json
    import os
    import subprocess
    import sys

    from conftest import SRC_DIR

    t_s, v_km_h = [0.0, 3.0, 10.0, 14.0, 18.0], [0.0, 0.0, 40.0, 40.0, 0.0]
    kw = {"soc_window": 0.01, "power_step_w": 500.0, "n_engine_speed": 8, "n_isa_torque": 5}
    cycle = make_cycle(t_s, v_km_h, "tiny")
    compiled = optimal(hev, cycle, settings=OptimalSettings(**kw)).summary
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    env["PYTHONPATH"] = os.pathsep.join([str(SRC_DIR)] + [env.get("PYTHONPATH", "")])
    proc = subprocess.run(
        [sys.executable, "-c", _INTERPRETED_DP, json.dumps([t_s, v_km_h, kw])],
        env=env, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    interpreted = json.loads(proc.stdout.strip().splitlines()[-1])
    assert interpreted["fuel_kg"] == pytest.approx(compiled["fuel_kg"], rel=1e-9)
    assert interpreted["soc_final"] == pytest.approx(compiled["soc_final"], rel=1e-9)
    assert compiled["fuel_kg"] > 0.0


def test_bev_backward_energy_beside_the_forward_run():
    """A BEV has no freedom: the backward battery energy on the same maps is within 2 % below
    the forward run's (measured +0.5 % on 10-15 and UDDS: the driver's speed error and the
    lags), with the same regeneration to 5 %."""
    result = hevsim.simulate("bev", "jp1015", {"fidelity": "fast"})
    sc = hevsim.score(result)
    assert sc.quantity == "battery_terminal_kwh"
    assert 0.0 < sc.excess < 0.02, sc.label
    assert sc.optimal.summary["regenerated_kwh"] == pytest.approx(
        result.summary["regenerated_kwh"], rel=0.05
    )


# --- the power-split and P2 bounds (issue 14) -------------------------------------------------

NEW_HYBRIDS = ("prius", "explorer_hev")


@pytest.fixture(scope="module")
def new_hybrid_runs():
    """The power-split and the P2 hybrid forward (built-in strategies) on FTP-75 and HWFET."""
    return {
        (name, cycle): hevsim.simulate(name, cycle)
        for name in NEW_HYBRIDS
        for cycle in ("ftp75", "hwfet")
    }


@pytest.mark.slow
@pytest.mark.parametrize("cycle", ("ftp75", "hwfet"))
@pytest.mark.parametrize("name", NEW_HYBRIDS)
def test_new_hybrid_bound_below_forward(new_hybrid_runs, name, cycle):
    """The bound lies below the forward run between the same SOCs, and its charge-sustaining
    economy above the forward run's SOC-corrected economy."""
    result = new_hybrid_runs[(name, cycle)]
    sc = hevsim.score(result)
    assert sc.quantity == "fuel_kg"
    assert sc.excess > 0.0, sc.label
    cs = optimal(name, cycle).summary
    assert cs["infeasible_steps"] == 0
    assert cs["fuel_economy_km_per_l"] > result.summary["fuel_economy_corrected_km_per_l"]


def test_power_split_bound_is_charge_sustaining():
    """Ends at the initial SOC to within one grid step; its trace adds up to the recursion's
    optimum; every machine within its envelope and MG1 within its speed limit."""
    vehicle = hevsim.load_vehicle("prius")
    bound = optimal(vehicle, "ftp75")
    s = bound.summary
    assert 0.0 <= s["soc_final"] - s["soc_initial"] < 0.0005
    assert s["fuel_kg"] == pytest.approx(s["dp_fuel_kg"], rel=2e-3)
    assert np.all(np.abs(bound["mg1_speed_rad_s"]) <= maps_max_speed(vehicle.mg1) + 1e-6)
    on = bound["engine_mode"] == 1
    # the engine runs some of the time, and is stopped some of the time (electric drive)
    assert 0 < np.sum(on) < len(on)
    assert np.all(bound["engine_speed_rad_s"][~on & (bound["engine_mode"] == 0)] == 0.0)


def maps_max_speed(machine):
    from hevsim.components.maps import isa_map

    return isa_map(machine).max_speed_rad_s


def test_p2_bound_is_charge_sustaining():
    """Ends at or above the initial SOC, above it by no more than the last stop regenerates
    (free: the brakes would take it otherwise) and one grid step."""
    bound = optimal("explorer_hev", "hwfet")
    s = bound.summary
    excess = s["soc_final"] - s["soc_initial"]
    assert excess >= 0.0
    assert s["fuel_kg"] == pytest.approx(s["dp_fuel_kg"], rel=2e-3)
    v = bound["vehicle_speed_m_s"]
    last_rise = int(np.nonzero(np.diff(v) > 0.0)[0][-1]) + 1
    last_stop_gain = s["soc_final"] - float(np.min(bound["soc"][last_rise:]))
    assert excess <= last_stop_gain + 0.0005
    gear = bound["gear"]
    assert set(np.unique(gear)) <= set(range(1, 11))


@pytest.mark.parametrize("name", NEW_HYBRIDS)
def test_new_hybrid_soc_grid_converges(name):
    """Halving the SOC step moves the bound's fuel by < 0.5 % (issue 14 acceptance)."""
    coarse = optimal(name, "ftp75", settings=OptimalSettings(soc_step=0.0005))
    fine = optimal(name, "ftp75", settings=OptimalSettings(soc_step=0.00025))
    assert abs(fine.summary["fuel_kg"] / coarse.summary["fuel_kg"] - 1.0) < 0.005


@pytest.mark.parametrize("name", NEW_HYBRIDS)
def test_hevsim_run_scores_the_new_hybrids(name):
    from typer.testing import CliRunner

    from hevsim import cli

    out = CliRunner().invoke(cli.app, ["run", "--vehicle", name, "--cycle", "jp1015"])
    assert out.exit_code == 0, out.output
    assert re.search(r"within \d+\.\d % of optimal", out.stdout)
