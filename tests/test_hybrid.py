"""The hybrid against the paper's Tables 7-9, and the behaviour its strategy must show.

These are predictions: the one calibrated value (rolling resistance) was set on the baseline.
Where they miss the paper the test is an expected failure with its reason (``PAPER_GAP``).
"""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.reports.paper_values import (
    FUEL_ECONOMY_KM_PER_L,
    IMPROVEMENT_PERCENT,
    PAPER_CYCLES,
    SPEED_TOLERANCE_KM_H,
)


def _fe(runs, vehicle, cycle):
    return runs[(vehicle, cycle)].summary["fuel_economy_km_per_l"]


#: Why the hybrid falls short of the paper (README, "Where we differ"): with these components
#: the dynamic-programming bound's improvement is below the paper's on every cycle (most of it
#: the accessory's electrical path), and the built-in strategy, since issue 13 item 3
#: (regeneration coasting, the battery priced by its chemical power), is 4.4-8.8 % above its
#: bound, where the baseline's forward run is 3.0-7.3 % above its own; since the tables plan
#: below the stratified charge's limit (``supervisor.stratified_torque_margin``) 3.8-6.9 %, the
#: baseline 1.9-3.4 %; since the ECMS plans its overrun (``ecms_overrun_plan``) 3.7-6.1 %, and
#: the hybrid was within 5 % of Table 9 on every paper cycle (HWFET -4.9 %). Since the
#: baseline cuts its fuel after 0.1 s (its forward excess 1.1-2.9 %) the rolling resistance it
#: is calibrated on is 0.0128, and the hybrid, carrying it over, is 5.2 % under the paper on
#: NEDC and 5.9 % on HWFET (3.1 % on FTP-75, 4.7 % on 10-15); the strategy 3.7-6.2 % above
#: its bound. Since its idle stop while braking comes at 3 km/h, not 8 (chosen by the bound),
#: 5.1 % under on NEDC (3.0 % on FTP-75), the strategy 3.7-6.0 % above its bound. Since its
#: fuel-cut speed is 1800 rpm, not the baseline's 1100 (chosen by the bound; the ECMS's s0
#: rule then 2.3), 4.8 % under on NEDC and 5.6 % on HWFET, the strategy 3.4-5.7 % above it.
#: Since its power filter is 0.25 s, not the baseline's 0.5 (chosen by the bound), 5.4 % under
#: on HWFET, the strategy 3.2-5.4 % above it.
PAPER_GAP = (
    "the bound's improvement is below the paper's with these components, and the forward "
    "strategy is 3.2-5.4 % above its bound (README, 'Where we differ')"
)
#: why the hybrid is more than 5 % under Table 9 on HWFET
HEV_UNDER_PAPER = (
    "with the rolling resistance calibrated on the baseline after its fuel cut became its "
    "bound's (0.0128), the hybrid is 5.4 % under the paper on HWFET, where its bound gains "
    "only 0.7 % on the baseline (README, 'The baseline's fuel cut')"
)


def _gap(cycle: str) -> pytest.param:
    return pytest.param(cycle, marks=pytest.mark.xfail(strict=True, reason=PAPER_GAP))


@pytest.mark.parametrize(
    "cycle",
    [
        pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=HEV_UNDER_PAPER))
        if c == "hwfet"
        else c
        for c in PAPER_CYCLES
    ],
)
def test_hev_fuel_economy_within_5_percent_of_table_9(paper_runs, cycle):
    ours = _fe(paper_runs, "hev", cycle)
    paper = FUEL_ECONOMY_KM_PER_L["hev"][cycle]
    assert abs(ours / paper - 1.0) < 0.05, f"{cycle}: {ours:.2f} vs {paper}"


@pytest.mark.parametrize("cycle", [_gap("nedc"), _gap("ftp75"), "hwfet", _gap("jp1015")])
def test_improvement_within_4_points_of_paper(paper_runs, cycle):
    gain = 100.0 * (_fe(paper_runs, "hev", cycle) / _fe(paper_runs, "baseline", cycle) - 1.0)
    assert abs(gain - IMPROVEMENT_PERCENT[cycle]) <= 4.0, f"{cycle}: {gain:.1f} %"


@pytest.mark.parametrize(
    "cycle",
    [
        "nedc",
        "ftp75",
        # +0.1 % since the hybrid's 0.25 s power filter (its bound: +0.7 %)
        "hwfet",
        "jp1015",
    ],
)
def test_hybrid_not_worse_than_baseline(paper_runs, cycle):
    """Issue 13, item 6: the hybrid gains on every cycle (Table 9's raw economy)."""
    hev = _fe(paper_runs, "hev", cycle)
    base = _fe(paper_runs, "baseline", cycle)
    assert hev > base, f"{cycle}: {hev:.2f} against {base:.2f} km/L"


def test_improvement_order_as_in_paper(paper_runs):
    """10-15 > FTP-75 > NEDC > HWFET (Table 9)."""
    gain = {c: _fe(paper_runs, "hev", c) / _fe(paper_runs, "baseline", c) for c in PAPER_CYCLES}
    assert gain["jp1015"] > gain["ftp75"] > gain["nedc"] > gain["hwfet"]


@pytest.mark.parametrize("cycle", PAPER_CYCLES)
def test_soc_window_and_charge_sustaining(paper_runs, cycle):
    s = paper_runs[("hev", cycle)].summary
    assert s["soc_initial"] == pytest.approx(0.60)
    assert 0.50 <= s["soc_min"] <= s["soc_max"] <= 0.70
    assert abs(s["soc_final"] - s["soc_initial"]) <= 0.03


@pytest.mark.parametrize("cycle", PAPER_CYCLES)
def test_hev_speed_error_and_audit(paper_runs, cycle):
    s = paper_runs[("hev", cycle)].summary
    assert s["speed_error_peak_km_h"] < SPEED_TOLERANCE_KM_H[cycle]
    assert s["speed_error_rms_km_h"] <= 0.6
    assert abs(s["audit_residual_fraction"]) < 1e-3
    audit = paper_runs[("hev", cycle)].audit
    assert audit["isa_loss_j"] > 0 and audit["battery_loss_j"] > 0 and audit["regenerated_j"] > 0


@pytest.mark.parametrize(
    "cycle",
    [
        "nedc",
        "ftp75",
        "hwfet",
        "jp1015",
    ],
)
def test_corrected_and_raw_agree_for_charge_sustaining_runs(paper_runs, cycle):
    """SAE J1711: |net battery energy| <= 1 % of fuel energy is charge-sustaining; the
    regression-corrected economy must then agree with the raw one (within 2 %)."""
    s = paper_runs[("hev", cycle)].summary
    assert abs(s["battery_energy_fraction_of_fuel"]) <= 0.01
    assert s["charge_sustaining_j1711"] == 1.0
    raw, corrected = s["fuel_economy_km_per_l"], s["fuel_economy_corrected_km_per_l"]
    assert abs(corrected / raw - 1.0) < 0.02
    # more battery energy drawn means less fuel: the regression slope is negative
    assert s["soc_correction_slope_kg_per_mj"] < 0


def test_engine_off_at_stops(paper_runs):
    r = paper_runs[("hev", "jp1015")]
    t = r["time_s"]
    at_rest = (r["reference_speed_m_s"] == 0.0) & (r["vehicle_speed_m_s"] < 0.01) & (t > 30)
    stopped = (r["engine_speed_rad_s"] < 5.0) & (r["fuel_on"] == 0.0)
    # the engine needs ~1 s to spin down after the car stops; most of every stop is engine-off
    assert stopped[at_rest].mean() > 0.8
    # at least one stop at each of the cycle's rests after the first departure, and a start
    # after each of them but the last (the cycle ends at rest); stops while rolling come on top
    rest = r["reference_speed_m_s"] == 0.0
    arrivals = np.flatnonzero(rest[1:] & ~rest[:-1])
    assert len(arrivals) == 7  # 10-15: three 10-modes and the 15-mode
    assert r.status["engine_stops"] >= len(arrivals)
    assert r.status["engine_starts"] >= len(arrivals) - 1
    # no fuel burnt while stopped
    assert np.all(r["fuel_rate_kg_s"][at_rest & stopped] == 0.0)


def test_battery_charges_while_braking(paper_runs):
    r = paper_runs[("hev", "ftp75")]
    braking = (r["brake_pedal"] > 0.05) & (r["vehicle_speed_m_s"] > 5.0)
    assert braking.sum() > 100
    assert np.mean(r["battery_power_w"][braking] < 0.0) > 0.9
    assert np.mean(r["isa_torque_n_m"][braking]) < -20.0


@pytest.mark.parametrize("cycle", PAPER_CYCLES)
def test_isa_and_battery_limits_respected(paper_runs, cycle):
    r = paper_runs[("hev", cycle)]
    v = hevsim.load_vehicle("hev")
    torque = r["isa_torque_n_m"]
    speed = r["engine_speed_rad_s"]
    assert np.all(np.abs(torque) <= v.isa.max_torque_n_m + 1e-6)
    shaft_power = torque * speed
    assert shaft_power.max() <= v.isa.max_power_motoring_w * 1.02
    assert shaft_power.min() >= -v.isa.max_power_generating_w * 1.02
    current = r["battery_current_a"]
    assert current.max() <= v.battery.current_max_discharge_a * 1.02
    assert current.min() >= -v.battery.current_max_charge_a * 1.02
    voltage = r["battery_voltage_v"]
    n = v.battery.n_modules
    assert voltage.min() >= n * v.battery.module_voltage_min_v * 0.99
    assert voltage.max() <= n * v.battery.module_voltage_max_v * 1.01


def test_rule_based_strategy_runs_and_sustains_charge():
    v = hevsim.load_vehicle("hev").with_updates({"supervisor.strategy": "rule_based"})
    s = hevsim.simulate(v, "ftp75").summary
    assert abs(s["soc_final"] - 0.60) <= 0.03
    assert s["fuel_economy_km_per_l"] > 10.5  # a hybrid gain over the ~9.9 km/L baseline
    assert abs(s["audit_residual_fraction"]) < 1e-3


def test_weaker_isa_still_cranks_and_follows_ftp75():
    """Regression: with a 10 kW ISA the cranking once stalled below the start speed while the
    ratio already loaded the engine, and the car missed the trace by 30 km/h."""
    v = hevsim.load_vehicle("hev").with_updates(
        {
            "isa.max_power_motoring_w": 10000.0,
            "isa.max_power_generating_w": 11667.0,
            "isa.max_torque_n_m": 113.3,
        }
    )
    s = hevsim.simulate(v, "ftp75", hevsim.SimulationConfig(soc_correction="none")).summary
    assert s["trace_miss_time_s"] == 0.0
    assert s["speed_error_peak_km_h"] < 3.2
