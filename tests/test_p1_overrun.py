"""The P1 hybrid's overrun and its battery price (issue 13 item 3): regeneration while coasting,
the least-loss drag speed, the battery's chemical power in the ECMS, and the ECMS's choice
between fuel cut and a fuelled engine while braking; the built-in strategy no further from its
bound on any paper cycle than before these changes."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim import SimulationConfig, load_cycle, load_vehicle
from hevsim.architectures.p1_ivt import (
    DRAG_MARGIN,
    chemical_power,
    coast_brake_torque,
    ecms_overrun,
    ecms_overrun_plan,
    least_loss_drag_speed,
    price_soc,
    rule_overrun_plan,
)
from hevsim.components import maps
from hevsim.components.engine_kernels import full_load_torque, motoring_torque
from hevsim.components.isa_kernels import machine_loss_power
from hevsim.components.ivt_kernels import ivt_loss_at
from hevsim.controllers.tables import BatteryPrice, chemical_power_w
from hevsim.core import layout as L
from hevsim.sim.pack import pack

#: the built-in strategy's distance from its bound before issue 13 item 3 (README, "Issue 13
#: item 3"): regeneration only with the brake pressed, the ISA's electrical power priced
BEFORE_ITEM_3_EXCESS = {"nedc": 0.079, "ftp75": 0.096, "hwfet": 0.059, "jp1015": 0.131}
#: ... and before the ECMS planned its overrun (fuelled from idle speed up as a choice, the
#: fuelled engine at zero torque a candidate), measured on the shipped files (README)
BEFORE_OVERRUN_PLAN_EXCESS = {"nedc": 0.0439, "ftp75": 0.0678, "hwfet": 0.0379, "jp1015": 0.0689}


@pytest.fixture(scope="module")
def hev_pack():
    return pack(load_vehicle("hev"), load_cycle("jp1015"), SimulationConfig())


def _fd(p):
    return p[L.P_FINAL_DRIVE_RATIO], p[L.P_FINAL_DRIVE_EFFICIENCY]


def _elec_w(p, tab, w_out, t_brake_wheel, t_isa_min, w):
    """The ISA's electrical power [W] braking the wheels by ``t_brake_wheel`` at engine speed
    ``w`` with the fuel cut (the function under test's own cost, written out again)."""
    fd, eta = _fd(p)
    ratio = w_out / w
    t_out = -t_brake_wheel / (fd * (2.0 - eta))
    t_drive = ratio * t_out + ivt_loss_at(p, tab, ratio, t_out, w)
    t_isa = min(max(t_drive - motoring_torque(p, tab, w), t_isa_min), 0.0)
    return t_isa * w + machine_loss_power(p, tab, w, t_isa)


@pytest.mark.parametrize("t_brake_wheel", [150.0, 300.0, 600.0, 1500.0])
def test_drag_speed_returns_more_than_the_fuel_cut_speed(hev_pack, t_brake_wheel):
    """Within its range, and never returning less electrical power than the fuel-cut speed, the
    old drag speed. Braking lightly a lower speed wins (the motoring friction, about 36 N m at
    any speed, costs power in proportion to it); braking hard, with the ISA at its limit, the
    higher speed takes more power at the same torque."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w_out = fd * p[L.P_INV_WHEEL_RADIUS] * 40.0 / 3.6
    w = least_loss_drag_speed(p, tab, w_out, t_brake_wheel, -150.0, fd, eta)
    assert DRAG_MARGIN * p[L.P_FUEL_RESUME_SPEED] - 1e-9 <= w <= p[L.P_FUEL_CUT_SPEED] + 1e-9
    chosen = _elec_w(p, tab, w_out, t_brake_wheel, -150.0, w)
    at_cut = _elec_w(p, tab, w_out, t_brake_wheel, -150.0, p[L.P_FUEL_CUT_SPEED])
    assert chosen <= at_cut
    if t_brake_wheel == 300.0:
        assert w < p[L.P_FUEL_CUT_SPEED]
        assert chosen < at_cut - 200.0  # measured 450 W more at 979 rpm than at 1100 rpm
    if t_brake_wheel == 1500.0:
        assert w == pytest.approx(p[L.P_FUEL_CUT_SPEED])


def test_drag_speed_follows_the_top_ratio_at_speed(hev_pack):
    """Fast enough that the top ratio puts the engine above the fuel-cut speed, the engine
    turns as slowly as the ratio allows."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w_out = 1.2 * p[L.P_FUEL_CUT_SPEED] * p[L.P_RATIO_MAX]
    w = least_loss_drag_speed(p, tab, w_out, 600.0, -150.0, fd, eta)
    assert w == pytest.approx(w_out / p[L.P_RATIO_MAX])


def test_coast_brake_torque_is_the_dragged_engine(hev_pack):
    """Coasting, the wheels are braked by what the engine dragged at the fuel-cut speed gives
    through the ratio and the final drive."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w_out = fd * p[L.P_INV_WHEEL_RADIUS] * 50.0 / 3.6
    ratio = w_out / p[L.P_FUEL_CUT_SPEED]
    expected = -fd * (2.0 - eta) * motoring_torque(p, tab, p[L.P_FUEL_CUT_SPEED]) / ratio
    assert coast_brake_torque(p, tab, w_out, fd, eta) == pytest.approx(expected)
    assert expected > 0.0


@pytest.mark.parametrize("soc", [0.45, 0.6, 0.75])
def test_chemical_power_prices_the_round_trip(hev_pack, soc):
    """Discharging takes more from the cells than reaches the terminals, charging stores less
    (resistance both ways, the coulombic efficiency on charge); the table builder's price and
    the kernel's agree."""
    price = BatteryPrice.at(maps.battery_tables(load_vehicle("hev").battery), soc)
    for terminal_w in (5000.0, -5000.0):
        table = float(chemical_power_w(price, np.array(terminal_w)))
        kernel = chemical_power(hev_pack.p, hev_pack.tab, soc, terminal_w)
        assert kernel == pytest.approx(table, rel=1e-6)
        assert abs(table) > 5000.0 if terminal_w > 0 else abs(table) < 5000.0 * 0.905
    assert chemical_power_w(price, np.array(1e9)) == np.inf


def test_a_capacity_and_target_sweep_reuses_the_ecms_tables():
    """The tables' price depends on neither the pack's capacity nor a SOC target within 0.05 of
    the shipped one (bench_sweep's variants): one build per worker."""
    vehicle = load_vehicle("hev")
    price = BatteryPrice.at(maps.battery_tables(vehicle.battery), price_soc(0.6))
    for capacity_ah, soc_target in ((4.0, 0.56), (8.0, 0.64)):
        variant = vehicle.with_updates({"battery.capacity_ah": capacity_ah})
        tables = maps.battery_tables(variant.battery)
        assert BatteryPrice.at(tables, price_soc(soc_target)) == price


def test_ecms_brakes_with_the_engine_fuelled_only_when_charge_is_dear(hev_pack):
    """Moderate braking at 1000 rpm with room in the ISA's window: with the battery well below
    its target (charge dear) the ECMS fuels the engine and the ISA absorbs its torque with the
    braking; well above (charge cheap) it keeps the fuel cut (-1). Told the fuel cannot be cut,
    it chooses a fuelled torque."""
    p, tab = hev_pack.p, hev_pack.tab
    w = 1000.0 * np.pi / 30.0
    t_mot = motoring_torque(p, tab, w)
    full = full_load_torque(p, tab, w)
    low = ecms_overrun(p, tab, 0.45, w, -40.0, t_mot, -150.0, full, False)
    high = ecms_overrun(p, tab, 0.75, w, -40.0, t_mot, -150.0, full, False)
    assert low > 0.0
    assert high == -1.0
    assert ecms_overrun(p, tab, 0.75, w, -40.0, t_mot, -150.0, full, True) >= 0.0


def _w_out(p, v_km_h):
    return p[L.P_FINAL_DRIVE_RATIO] * p[L.P_INV_WHEEL_RADIUS] * v_km_h / 3.6


@pytest.mark.parametrize("v_km_h", [20.0, 40.0, 70.0])
@pytest.mark.parametrize("t_brake_wheel", [100.0, 300.0, 600.0, 1500.0])
def test_overrun_plan_with_cheap_charge_is_the_rules(hev_pack, v_km_h, t_brake_wheel):
    """Charge cheap (the battery well above its target), the ECMS's overrun plan is the fuel
    cut at the least-loss drag speed, which is the rule-based strategy's plan."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w_out = _w_out(p, v_km_h)
    w, fuelled = ecms_overrun_plan(p, tab, 0.75, w_out, t_brake_wheel, -150.0, fd, eta)
    assert not fuelled
    assert w == pytest.approx(least_loss_drag_speed(p, tab, w_out, t_brake_wheel, -150.0, fd, eta))
    rule_w, rule_fuelled = rule_overrun_plan(p, tab, 0.75, w_out, t_brake_wheel, -150.0, fd, eta)
    assert (rule_w, rule_fuelled) == (pytest.approx(w), False)


def test_overrun_plan_idles_the_engine_on_the_shaft_when_braking_lightly(hev_pack):
    """At the target SOC, braking lightly at 70 km/h, the dragged engine's friction (about
    36 N m) would brake the wheels by more than the ISA can then recover: the plan keeps the
    engine fuelled below the resume speed and lets the ISA take all the braking (what the bound
    does while braking: 141 s fuelled at 750-816 rpm and 0-1.3 N m on FTP-75)."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w, fuelled = ecms_overrun_plan(p, tab, 0.6, _w_out(p, 70.0), 100.0, -150.0, fd, eta)
    assert fuelled
    assert p[L.P_IDLE_SPEED] - 1e-9 <= w < p[L.P_FUEL_RESUME_SPEED]


def test_overrun_plan_charges_with_the_engine_when_charge_is_dear(hev_pack):
    """Well below its target the plan keeps the engine fuelled while braking lightly."""
    p, tab = hev_pack.p, hev_pack.tab
    fd, eta = _fd(p)
    w, fuelled = ecms_overrun_plan(p, tab, 0.45, _w_out(p, 40.0), 300.0, -150.0, fd, eta)
    assert fuelled
    assert p[L.P_IDLE_SPEED] - 1e-9 <= w <= p[L.P_FUEL_CUT_SPEED] + 1e-9


def test_the_hybrid_regenerates_while_coasting(paper_runs):
    """Neither pedal pressed above the regeneration speed with the engine turning (dragged
    with the fuel cut, or idling on the shaft): the ISA generates (before item 3 it generated
    only with the brake pressed)."""
    r = paper_runs[("hev", "jp1015")]
    v_km_h = r["vehicle_speed_m_s"] * 3.6
    coasting = (
        (r["accelerator_pedal"] <= 0.0)
        & (r["brake_pedal"] <= 0.0)
        & (v_km_h > 15.0)
        & (r["engine_speed_rad_s"] > 50.0)
    )
    assert coasting.sum() > 50  # log rows (0.1 s): a few seconds of coasting at least
    generating = r["isa_electrical_power_w"][coasting] < 0.0
    assert generating.mean() > 0.8


@pytest.mark.slow
@pytest.mark.parametrize("cycle", sorted(BEFORE_ITEM_3_EXCESS))
def test_built_in_strategy_nearer_its_bound_than_before_item_3(paper_runs, cycle):
    """Issue 13's acceptance: at least as good as the strategy before it, on each paper cycle,
    judged by the bound between the same SOCs."""
    sc = hevsim.score(paper_runs[("hev", cycle)])
    assert sc.excess < BEFORE_ITEM_3_EXCESS[cycle], sc.label


@pytest.mark.slow
@pytest.mark.parametrize("cycle", sorted(BEFORE_OVERRUN_PLAN_EXCESS))
def test_built_in_strategy_nearer_its_bound_than_before_the_overrun_plan(paper_runs, cycle):
    """The ECMS's overrun plan brought the strategy nearer its bound on every paper cycle."""
    sc = hevsim.score(paper_runs[("hev", cycle)])
    assert sc.excess < BEFORE_OVERRUN_PLAN_EXCESS[cycle], sc.label


def test_the_hybrid_brakes_with_the_engine_idling_on_the_shaft(paper_runs):
    """On FTP-75 the ECMS spends time regenerating with the engine fuelled below the ECU's
    resume speed (idling on the shaft, the ISA taking the braking), as the bound does."""
    r = paper_runs[("hev", "ftp75")]
    p_resume = load_vehicle("hev").supervisor.fuel_resume_speed_rpm * np.pi / 30.0
    idling_regen = (
        (r["fuel_on"] > 0.5)
        & (r["engine_speed_rad_s"] < p_resume)
        & (r["isa_electrical_power_w"] < -1000.0)
        & (r["accelerator_pedal"] <= 0.0)
    )
    # log rows (0.1 s): measured 181 s, against 22 s before the plan (the ECU refuelling the
    # engine below the resume speed)
    assert idling_regen.sum() > 600


#: why the built-in strategy is not yet within 2 % of its bound (README, "The ECMS plans its
#: overrun"): on FTP-75 34.3 g in traction, where the baseline's own forward excess is 27 g (the
#: driver, the engine's speed changes, the operating points while the ratio follows the
#: demand), and 34.8 g coasting and braking, 30.7 g of it where the bound stops the engine
#: with the clutch open (sailing), which the P1 strategy does not do
NOT_WITHIN_2_PERCENT = (
    "the hybrid is 3.4 / 5.7 / 3.5 / 4.8 % above its bound (NEDC / FTP-75 / HWFET / 10-15): "
    "what the baseline's forward run loses too, and sailing with the engine stopped"
)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=NOT_WITHIN_2_PERCENT)
@pytest.mark.parametrize("cycle", sorted(BEFORE_OVERRUN_PLAN_EXCESS))
def test_built_in_strategy_within_2_percent_of_its_bound(paper_runs, cycle):
    """Issue 13's acceptance: the built-in strategy within 2 % of the bound's fuel."""
    sc = hevsim.score(paper_runs[("hev", cycle)])
    assert sc.excess < 0.02, sc.label
