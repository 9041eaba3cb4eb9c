"""Where a run spends what the bound does not (``Score.by_phase``): the run's fuel or battery
energy beside the bound's on each phase of the cycle's demand, and the coast and brake split
by the bound's engine decision (issue 13: a gap explained by the bound, for any strategy)."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.optimal import Score, optimal
from hevsim.optimal.dp import PHASE_NAMES
from hevsim.optimal.score import ScoreShare

PHASES = list(PHASE_NAMES.values())


@pytest.fixture(scope="module")
def hev_score():
    run = hevsim.simulate(hevsim.load_vehicle("hev"), hevsim.load_cycle("jp1015"))
    return run, hevsim.score(run)


def _main(shares):
    return [s for s in shares if s.phase in PHASES]


def test_the_phases_add_up_to_the_run_and_to_the_bound(hev_score):
    run, sc = hev_score
    shares = sc.by_phase()
    main = _main(shares)
    assert [s.phase for s in main] == PHASES
    assert all(isinstance(s, ScoreShare) for s in shares)
    # every step is in exactly one phase
    assert sum(s.seconds for s in main) == pytest.approx(float(run.cycle.time_s[-1]), abs=1.0)
    assert sum(s.forward for s in main) == pytest.approx(run.summary["fuel_kg"], rel=1e-6)
    assert sum(s.bound for s in main) == pytest.approx(sc.bound, rel=1e-9)


def test_coast_and_brake_splits_by_the_bound_engine(hev_score):
    _, sc = hev_score
    shares = sc.by_phase()
    coast = next(s for s in shares if s.phase == "coast and brake")
    split = [s for s in shares if s.phase.startswith("coast and brake, ")]
    assert {s.phase for s in split} >= {
        "coast and brake, the bound's engine stopped",
        "coast and brake, the bound's engine fuelled",
    }
    assert sum(s.seconds for s in split) == pytest.approx(coast.seconds)
    assert sum(s.forward for s in split) == pytest.approx(coast.forward, rel=1e-9)
    assert sum(s.bound for s in split) == pytest.approx(coast.bound, rel=1e-9)
    stopped = next(s for s in split if s.phase.endswith("engine stopped"))
    assert stopped.bound == 0.0  # the bound burns nothing where it stops its engine


def test_the_hybrid_loses_most_while_coasting_and_braking(hev_score):
    """What the shares say of the paper's hybrid on 10-15 (README, "Where the forward runs
    lose"): it burns more than the bound in traction and more again while coasting and
    braking, where the bound's engine is stopped or its fuel cut; at rest both stop it."""
    _, sc = hev_score
    share = {s.phase: s for s in sc.by_phase()}
    assert share["traction"].forward > share["traction"].bound
    coast = share["coast and brake"]
    assert coast.forward - coast.bound > share["traction"].forward - share["traction"].bound
    assert share["standstill"].forward < 0.001 * sc.forward


def test_a_battery_electric_run_shares_its_battery_energy():
    run = hevsim.simulate(hevsim.load_vehicle("bev"), hevsim.load_cycle("jp1015"))
    sc = hevsim.score(run)
    assert sc.quantity == "battery_terminal_kwh"
    share = {s.phase: s for s in sc.by_phase()}
    assert set(share) == set(PHASES)  # no engine, no split
    main = [share[p] for p in PHASES]
    # the run's battery power integrated on its log (0.1 s) against its own energy figure
    assert sum(s.forward for s in main) == pytest.approx(sc.forward, rel=0.01)
    assert sum(s.bound for s in main) == pytest.approx(sc.bound, rel=1e-9)
    # braking returns energy, in the run and in the bound
    assert share["coast and brake"].forward < 0.0 and share["coast and brake"].bound < 0.0


def test_a_score_without_its_run_says_so(hev_score):
    _, sc = hev_score
    bare = Score(sc.forward, sc.bound, sc.excess, sc.quantity, sc.optimal)
    with pytest.raises(ValueError, match="no run"):
        bare.by_phase()


def test_the_score_figure(hev_score, tmp_path):
    from hevsim.reports.optimal_plot import plot_score

    _, sc = hev_score
    path = plot_score(sc, tmp_path / "score.png")
    assert path.stat().st_size > 5000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_bound_records_each_step_demand():
    bound = optimal("baseline", "nedc")
    phase = np.asarray(bound["demand_phase"])
    assert phase.shape == bound["fuel_rate_kg_s"].shape
    assert set(np.unique(phase)) == set(PHASE_NAMES)
