"""The strategy's tables plan below the stratified charge's limit
(``supervisor.stratified_torque_margin``): the planned engine, the planned line, the plant's
engine left alone, and what it does to the baseline's distance from its backward minimum."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hevsim
from hevsim.architectures.ivt_driveline import planning_engine
from hevsim.components.engine import torque_n_m_from_bmep
from hevsim.errors import VehicleFileError
from hevsim.sim.pack import pack

RPM = np.pi / 30.0


def _with_margin(name: str, margin: float) -> hevsim.VehicleConfig:
    vehicle = hevsim.load_vehicle(name)
    sup = vehicle.supervisor.model_copy(update={"stratified_torque_margin": margin})
    return vehicle.model_copy(update={"supervisor": sup})


def test_the_shipped_paper_vehicles_plan_with_the_margin():
    assert hevsim.load_vehicle("baseline").supervisor.stratified_torque_margin == 0.15
    assert hevsim.load_vehicle("hev").supervisor.stratified_torque_margin == 0.15


def test_a_margin_on_an_engine_without_a_stratified_charge_is_refused():
    with pytest.raises(
        VehicleFileError, match=r"supervisor\.stratified_torque_margin = 0\.15 needs"
    ):
        hevsim.load_vehicle("baseline").with_updates({"engine.stratified_max_bmep_bar": 0.0})
    homogeneous = hevsim.load_vehicle("baseline").with_updates(
        {"engine.stratified_max_bmep_bar": 0.0, "supervisor.stratified_torque_margin": 0.0}
    )
    assert planning_engine(homogeneous) is homogeneous.engine


def test_the_planned_engine_lowers_only_the_stratified_limit():
    vehicle = _with_margin("baseline", 0.15)
    planned = planning_engine(vehicle)
    assert planned.stratified_max_bmep_bar == pytest.approx(
        0.85 * vehicle.engine.stratified_max_bmep_bar
    )
    rest = planned.model_dump(exclude={"stratified_max_bmep_bar"})
    assert rest == vehicle.engine.model_dump(exclude={"stratified_max_bmep_bar"})
    unchanged = _with_margin("baseline", 0.0)
    assert planning_engine(unchanged) is unchanged.engine


def test_the_line_leaves_the_band_below_the_limit_and_the_plant_its_engine(short_cycle):
    """Without a margin the line rides the stratified limit wherever the engine runs below the
    mode's top speed at more than light load; with it the line leaves the band below the limit
    (the line's wheel power over its engine speed, which the driveline's losses and the
    accessory keep 10-20 % below the brake torque, from 0.75 to 0.87 of the limit's torque). The
    plant's engine map is the vehicle's either way."""
    engine = hevsim.load_vehicle("baseline").engine
    t_limit = float(torque_n_m_from_bmep(engine, engine.stratified_max_bmep_bar))
    w_limit = engine.stratified_max_speed_rpm * RPM
    in_band = {}
    fuel_maps = {}
    for m in (0.0, 0.15):
        run = pack(_with_margin("baseline", m), short_cycle, hevsim.SimulationConfig())
        fuel_maps[m] = run.engine_map.fuel_rate_kg_s
        tables = run.maps["tables"]
        w_line = tables.optimal_speed_rad_s
        ratio = tables.wheel_power_grid_w[:, None] / w_line / t_limit
        below_top = w_line < 0.95 * w_limit
        in_band[m] = int(np.sum(below_top & (ratio > 0.75) & (ratio <= 0.87)))
    assert np.array_equal(fuel_maps[0.15], fuel_maps[0.0])
    assert in_band[0.0] > 200
    assert in_band[0.15] < 0.05 * in_band[0.0]


@pytest.mark.slow
def test_the_margin_brings_the_baseline_nearer_its_backward_minimum_on_10_15():
    """Without it the baseline's forward run burnt 7.3 % above the backward minimum on 10-15,
    most of it while accelerating, its torque over the stratified limit."""
    config = hevsim.SimulationConfig(on_trace_miss="ignore", soc_correction="none")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        excess = {
            m: hevsim.score(hevsim.simulate(_with_margin("baseline", m), "jp1015", config)).excess
            for m in (0.0, 0.15)
        }
    assert excess[0.15] < excess[0.0] - 0.02
