"""The baseline's overrun fuel cut: its delay and lowest speed are the vehicle's (issue 13,
item 6: chosen by the baseline's bound, README "The baseline's fuel cut")."""

from __future__ import annotations

import pytest

import hevsim
from hevsim.errors import VehicleFileError

#: the baseline's fuel [kg] as ``tests/test_paper_unchanged.py`` pinned it before the delay
#: became a field: the ECU's 0.5 s, no cut below 10 km/h, rolling resistance 0.0124. A change
#: that moves the model on purpose drops this check (it proved the refactor), not re-pins it
BEFORE_THE_FIELD_KG = {"nedc": 0.818873071452754, "jp1015": 0.3351323968198586}


def _baseline(**supervisor):
    updates = {f"supervisor.{k}": v for k, v in supervisor.items()}
    return hevsim.load_vehicle("baseline").with_updates(updates)


@pytest.mark.parametrize("cycle", sorted(BEFORE_THE_FIELD_KG))
def test_the_former_settings_give_the_former_fuel_exactly(cycle):
    """The field replaced a constant of the ECU without changing what it computes."""
    vehicle = _baseline(fuel_cut_delay_s=0.5, fuel_cut_min_vehicle_speed_km_h=10.0).with_updates(
        {"body.rolling_resistance_coefficient": 0.0124}
    )
    result = hevsim.simulate(vehicle, cycle, hevsim.SimulationConfig(log_interval_s=1.0))
    assert result.summary["fuel_kg"] == BEFORE_THE_FIELD_KG[cycle]


def test_a_longer_delay_cuts_the_fuel_later_and_burns_more():
    """On 10-15: the fuel is cut for less time, and more fuel burnt, the longer the delay."""
    config = hevsim.SimulationConfig(log_interval_s=1.0)
    runs = [hevsim.simulate(_baseline(fuel_cut_delay_s=d), "jp1015", config) for d in (0, 0.1, 0.5)]
    cut_s = [r.summary["fuel_cut_time_s"] for r in runs]
    fuel_kg = [r.summary["fuel_kg"] for r in runs]
    assert cut_s[0] > cut_s[1] > cut_s[2]
    assert fuel_kg[0] < fuel_kg[1] < fuel_kg[2]


def test_a_hybrid_refuses_the_baseline_strategys_delay():
    """The hybrids cut the fuel on every overrun: the field is the baseline strategy's."""
    with pytest.raises((VehicleFileError, ValueError), match="fuel_cut_delay_s"):
        hevsim.load_vehicle("hev").with_updates({"supervisor.fuel_cut_delay_s": 0.1})
