"""The P1 bound that pays for engine starts (``OptimalSettings.paid_starts``): its recursion
against brute force, its trace against its own summary, and still a bound of the forward
run."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hevsim
from hevsim import cli
from hevsim.components.isa_kernels import machine_loss_power
from hevsim.controllers.optimal_kernels import MODE_OFF, dp_backward_starts, soc_change
from hevsim.core import layout as L
from hevsim.optimal import OptimalSettings, optimal
from hevsim.sim.pack import pack

PAID = OptimalSettings(paid_starts=True)


def test_recursion_equals_brute_force():
    """On a synthetic problem where every control moves the SOC by whole nodes (so reading the
    cost-to-go between nodes is exact), the recursion with the engine's state is the best of
    every sequence of stops, starts and running controls: a start draws ``shift`` more power
    nodes in its step, stopping is free, the engine may stop only where ``off_ok``."""
    rng = np.random.default_rng(17)
    n_steps, n_p, n_soc = 6, 5, 11
    ds = 0.01
    fuel = rng.uniform(0.1, 1.0, (n_steps, n_p))
    fuel[2, 4] = np.inf
    off_ok = np.array([True, False, True, True, False, True])
    moves = np.array([2, 1, 0, -1, -2])  # more power drawn, lower SOC
    n_zero, shift = 2, 1
    dsoc = np.tile(moves * ds, (n_soc, 1)).astype(float)
    i_start = i_end = 5
    on = np.full((n_steps + 1, n_soc), np.inf)
    on[n_steps, i_end:] = 0.0
    off = on.copy()
    start = on.copy()
    fuel_off = np.full((n_steps, n_p), np.inf)
    fuel_off[off_ok, n_zero] = 0.0
    dp_backward_starts(fuel, fuel_off, dsoc, shift, 0.5, ds, 1.0, on, off, start)

    best = np.inf
    choices = [-1, *range(n_p)]  # -1: stopped
    for seq in itertools.product(choices, repeat=n_steps):
        i, total, running = i_start, 0.0, None
        for k, n in enumerate(seq):
            if n < 0:
                if not off_ok[k]:
                    total = np.inf
                    break
                i += moves[n_zero]
                running = False
            else:
                node = n if running in (None, True) else n + shift
                if node >= n_p:
                    total = np.inf
                    break
                i += moves[node]
                total += fuel[k, n]
                running = True
            if not 0 <= i < n_soc:
                total = np.inf
                break
        if i >= i_end:
            best = min(best, total)
    assert np.isfinite(best)
    assert min(on[0, i_start], off[0, i_start]) == pytest.approx(best, rel=1e-12)


def bounds_beside_a_run(name, cycle="jp1015"):
    """A vehicle's forward run on ``cycle`` and its bounds with free and with paid starts,
    both from the run's own start and end SOC: (vehicle, run, free, paid, packed p)."""
    vehicle = hevsim.load_vehicle(name)
    run = hevsim.simulate(vehicle, cycle, {"soc_correction": "none"})
    ends = {"initial_soc": run.summary["soc_initial"], "final_soc": run.summary["soc_final"]}
    free = optimal(vehicle, cycle, **ends)
    paid = optimal(vehicle, cycle, settings=PAID, **ends)
    p = pack(vehicle, hevsim.load_cycle(cycle), hevsim.SimulationConfig()).p
    return vehicle, run, free, paid, p


def assert_a_dearer_bound_still_below_the_run(run, free, paid):
    """Paying for starts can only cost (any paid trajectory is one the free bound may
    drive); the result is still a bound of the forward run, which pays more for each start;
    its trace is its cost."""
    s = paid.summary
    assert s["fuel_kg"] >= free.summary["fuel_kg"] * (1.0 - 1e-4)
    assert s["fuel_kg"] < float(run["fuel_mass_kg"][-1])
    assert s["fuel_kg"] == pytest.approx(s["dp_fuel_kg"], rel=2e-3)


@pytest.fixture(scope="module")
def town():
    """The HEV on 10-15, forward, and its bound with free and with paid starts."""
    return bounds_beside_a_run("hev")


def test_paid_starts_cost_fuel_and_stay_below_the_forward_run(town):
    _, run, free, paid, p = town
    s = paid.summary
    # the start price: the input shaft's kinetic energy at the engine's start speed
    assert s["engine_start_energy_j"] == pytest.approx(
        0.5 * p[L.P_INPUT_INERTIA] * p[L.P_ENGINE_START_SPEED] ** 2
    )
    assert s["engine_start_energy_j"] > 500.0
    assert s["engine_starts"] > 0
    assert_a_dearer_bound_still_below_the_run(run, free, paid)
    assert 0.0 <= s["soc_final"] - run.summary["soc_final"] < 2e-3


def test_the_trace_pays_each_start_from_the_battery(town):
    """Every stopped-to-running step of the trace is a start counted in the summary, and its
    ISA power carries the start's energy over the step; a stopped engine turns nothing."""
    _, _, _, paid, _ = town
    mode = paid["engine_mode"].astype(int)
    stopped = mode == MODE_OFF
    starts = np.flatnonzero(stopped[:-1] & ~stopped[1:]) + 1
    assert len(starts) == paid.summary["engine_starts"]
    assert np.all(paid["engine_speed_rad_s"][stopped] == 0.0)
    assert np.all(paid["isa_electrical_power_w"][stopped] == 0.0)
    # the start's ISA power is the running engine's ISA power plus the price over the step
    dt = paid.summary["dt_s"]
    price_w = paid.summary["engine_start_energy_j"] / dt
    packed = pack(paid.vehicle, paid.cycle, hevsim.SimulationConfig())
    p, tab = packed.p, packed.tab
    w = paid["engine_speed_rad_s"][starts]
    t_isa = paid["isa_torque_n_m"][starts]
    running_w = np.array(
        [t * x + machine_loss_power(p, tab, x, t) for t, x in zip(t_isa, w, strict=True)]
    )
    extra_w = paid["isa_electrical_power_w"][starts] - running_w
    assert np.all(np.abs(extra_w - price_w) < 0.25 * price_w)
    # the battery's power moved the SOC, start energy included
    soc = paid["soc"]
    p_batt = paid["battery_power_w"]
    step = np.array([soc_change(p, tab, soc[k], p_batt[k], dt) for k in range(len(p_batt))])
    assert np.allclose(np.diff(soc), step, rtol=1e-9, atol=1e-12)


def test_hevsim_optimal_paid_starts():
    result = CliRunner().invoke(cli.app, ["optimal", "hev", "jp1015", "--paid-starts", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["engine_starts"] > 0
    assert doc["engine_start_energy_j"] > 0.0
    table = CliRunner().invoke(cli.app, ["optimal", "hev", "jp1015", "--paid-starts"])
    assert "engine starts, each paid" in table.stdout


@pytest.mark.parametrize("name", ["baseline", "prius", "cx5_at", "bev"])
def test_other_architectures_refuse_paid_starts(name):
    """Paid starts are the P1's, the series' and the P2's bounds': any other architecture says
    so rather than ignore the setting."""
    with pytest.raises(hevsim.errors.ConfigurationError, match="p1_ivt, series, p2_at only"):
        optimal(name, "jp1015", settings=PAID)


def test_the_series_bound_pays_its_genset_starts():
    """The series hybrid's genset: with starts paid its bound costs at least the free one,
    each start is counted once (the trace's own count agrees) and draws the genset shaft's
    kinetic energy at its start speed from the battery; still below the forward run."""
    _, run, free, paid, p = bounds_beside_a_run("note_epower")
    s = paid.summary
    assert s["engine_start_energy_j"] == pytest.approx(
        0.5 * p[L.P_INPUT_INERTIA] * p[L.P_ENGINE_START_SPEED] ** 2
    )
    assert_a_dearer_bound_still_below_the_run(run, free, paid)
    assert s["engine_starts"] <= free.summary["genset_starts"]
    assert s["genset_starts"] == s["engine_starts"]


def test_a_run_scores_against_the_bound_that_pays_for_starts(town):
    """``hevsim.score`` with paid starts: the same run, a higher bound, a smaller distance, and
    the label says which bound it is."""
    _, run, _, _, _ = town
    free = hevsim.score(run)
    paid = hevsim.score(run, settings=OptimalSettings(soc_step=0.001, paid_starts=True))
    assert paid.bound > free.bound
    assert 0.0 < paid.excess < free.excess
    assert paid.label.endswith("of optimal (starts paid)")
    assert free.label.endswith("of optimal")


def test_the_p2_bound_pays_its_engine_starts():
    """The P2 hybrid: the engine's own inertia (K0 open) at its start speed, per start; the
    bound at or above the free one and below the forward run; its stopped steps are electric
    (engine still), its starts counted in the trace."""
    from hevsim.components.k0_clutch_kernels import P_ENGINE_INERTIA

    _, run, free, paid, p = bounds_beside_a_run("explorer_hev")
    s = paid.summary
    assert s["engine_start_energy_j"] == pytest.approx(
        0.5 * p[P_ENGINE_INERTIA] * p[L.P_ENGINE_START_SPEED] ** 2
    )
    assert_a_dearer_bound_still_below_the_run(run, free, paid)
    stopped = paid["engine_mode"].astype(int) == MODE_OFF
    assert np.all(paid["engine_speed_rad_s"][stopped] == 0.0)
    assert int(np.sum(stopped[:-1] & ~stopped[1:])) == s["engine_starts"] > 0
