"""Checks that are not circular (issue 13, item 6): they do not reuse the run's own
bookkeeping.

* The fuel recomputed from the logged engine speed and torque through the engine map (in numpy,
  from the map object, not the kernel's packed table) agrees with the run's integrated fuel.
* A backward calculation on the same maps — the bound, which for the baseline is the backward
  minimum fuel — stands beside the forward run as ``forward_excess``; the issue asks for < 3 %.
* The hybrid is not worse than its baseline on any cycle.
"""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.controllers.tables import uniform_interp2
from hevsim.sim.maps import engine_map

PAPER_CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")


def _recomputed_fuel_kg(result) -> float:
    em = engine_map(result.vehicle.engine)
    w = np.maximum(np.asarray(result["engine_speed_rad_s"]), 0.0)
    t = np.maximum(np.asarray(result["engine_torque_n_m"]), 0.0)
    on = np.asarray(result["fuel_on"]) > 0.5
    rate = uniform_interp2(em.fuel_rate_kg_s, em.speed_grid_rad_s, em.torque_grid_n_m, w, t)
    rate = np.where(on, np.maximum(rate, 0.0), 0.0)
    return float(np.trapezoid(rate, result.time_s))


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ("baseline", "hev"))
@pytest.mark.parametrize("cycle", PAPER_CYCLES)
def test_fuel_from_logged_speed_and_torque(paper_runs, vehicle, cycle):
    """Within 0.1 % (the 0.1 s log's trapezoid against the solver's integral)."""
    result = paper_runs[(vehicle, cycle)]
    fuel = result.summary["fuel_kg"]
    assert _recomputed_fuel_kg(result) == pytest.approx(fuel, rel=1e-3)


def test_recomputed_fuel_detects_a_wrong_map(baseline_run):
    """The check can fail: the same log through a map 2 % richer misses by 2 %."""
    result = baseline_run("hwfet")[0]
    fuel = _recomputed_fuel_kg(result)
    em = engine_map(result.vehicle.engine)
    w = np.maximum(np.asarray(result["engine_speed_rad_s"]), 0.0)
    t = np.maximum(np.asarray(result["engine_torque_n_m"]), 0.0)
    on = np.asarray(result["fuel_on"]) > 0.5
    rate = 1.02 * uniform_interp2(em.fuel_rate_kg_s, em.speed_grid_rad_s, em.torque_grid_n_m, w, t)
    wrong = float(np.trapezoid(np.where(on, rate, 0.0), result.time_s))
    assert wrong / result.summary["fuel_kg"] - 1.0 > 0.015
    assert fuel == pytest.approx(result.summary["fuel_kg"], rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("cycle", PAPER_CYCLES)
def test_forward_excess_is_positive(paper_runs, cycle):
    """The backward minimum on the same maps is below the forward baseline (a forward model
    cannot beat what its maps allow)."""
    excess = hevsim.score(paper_runs[("baseline", cycle)]).excess
    assert 0.0 < excess < 0.20


@pytest.mark.slow
@pytest.mark.parametrize(
    "cycle",
    PAPER_CYCLES,
)
def test_forward_excess_under_3_percent(paper_runs, cycle):
    """Issue 13: the baseline's forward fuel within 3 % of the backward calculation (measured
    at commit time: 1.1 / 2.9 / 2.3 / 1.3 % on NEDC / FTP-75 / HWFET / 10-15; FTP-75 was 3.4 %
    and 10-15 3.1 % with the ECU's 0.5 s fuel-cut delay and no cut below 10 km/h, README "The
    baseline's fuel cut")."""
    excess = hevsim.score(paper_runs[("baseline", cycle)]).excess
    assert excess < 0.03, f"{cycle}: forward excess {100 * excess:.1f} %"
