"""The paper's Tables 7-9 as this build gives them: a guard against accidental change.

Pinned from the build of issue 13 items 4 and 5 (branch wt-driver), with the default
SimulationConfig. They changed deliberately from the figures of the build before (8d12644 /
issue 10, which this file pinned until then) because:

* the driver has a coast band between the pedals (``driver.coast_band``) and presses the brake
  at a limited rate (``driver.brake_pedal_rate_per_s``): the brake is no longer dabbed against
  a powertrain still driving (FTP-75 baseline: 1460 accelerator-to-brake switches and 0.78 MJ
  braked against positive IVT torque before, 84 and 0.15 MJ now);
* the baseline's rolling resistance was re-calibrated once after it by the recorded rule
  (0.0105 -> 0.0121, ``vehicles/baseline.toml``), and the hybrid carries it over;
* the ISA's no-load loss is physical (iron and friction, the inverter idle) instead of the
  source map's fill column bridged, and the hybrid's accessory draws through a DC/DC converter
  (``accessory.dc_dc_efficiency`` 0.90).

The hybrid's figures changed deliberately once more with issue 13 item 3: it regenerates while
coasting as well as braking (fuel cut at once, the engine dragged at its least-loss speed), its
ECMS prices the battery's chemical power (``ecms_equivalence_factor`` 2.3 -> 2.7 by its rule)
and decides the engine while braking; the baseline's did not move.

Both moved once more with ``supervisor.stratified_torque_margin`` 0.15: the optimal line and the
ECMS tables plan the engine 15 % below the stratified charge's BMEP limit, so the torque a
lagging speed target adds while the demand rises stays stratified (chosen by the baseline's
bound: its largest forward excess on the paper's cycles 7.3 -> 3.4 %); the calibration rule
then re-set the rolling resistance 0.0121 -> 0.0124, and the ECMS's s0 rule 2.7 -> 2.5.

The hybrid's moved once more when the ECMS planned its overrun (``ecms_overrun_plan``): while
the car coasts or brakes it may keep the engine fuelled from idle speed up, idling on the shaft
with the ISA taking all the braking, instead of dragging it with the fuel cut at 978 rpm or
more; the fuelled engine at zero torque became a candidate, and the ISA torque of a fuelled
candidate is clipped to its window (the hybrid nearer its bound on every paper cycle:
4.4 / 6.8 / 3.8 / 6.9 -> 3.9 / 6.1 / 3.7 / 5.1 %). The s0 rule still gives 2.5; the baseline's
figures did not move.

Re-pinned, not moved (issue 12): the locked IVT's torque solve starts in the last evaluation's
map cell and reads each cell's line from its lower point, and the driver's filter and the solve
multiply by reciprocals computed off their critical paths; rounding changes that move these
figures by at most 3.6e-9 relative, re-pinned so that the tests pinning them exactly
(``tests/test_ambient_battery_thermal.py``) stay exact.

Both moved once more when the baseline's ECU cut the fuel once the accelerator has been
released for 0.1 s instead of 0.5 s (``supervisor.fuel_cut_delay_s``) and down to 5 km/h
(``fuel_cut_min_vehicle_speed_km_h`` 10 -> 5), as the baseline's bound prefers (its largest
forward excess on the paper's cycles 3.39 -> 2.88 %, under issue 13's 3 % on all four); the
calibration rule then re-set the rolling resistance 0.0124 -> 0.0128, which the hybrid carries
over. The s0 rule still gives 2.5.

The hybrid's moved once more when its idle stop while braking came down from 8 km/h to 3
(``supervisor.engine_off_vehicle_speed_km_h``, chosen by the bound: on a 1 km/h grid 0-12 the
hybrid's largest distance from its bound over the paper cycles is least at 1-4 km/h, 6.03 %
against 6.18 % at 8; ``benchmarks/strategy_grid.py``). The baseline's figures did not move.

The hybrid's moved once more when its fuel-cut speed rose from 1100 rpm (the baseline's, typical)
to 1800 (``supervisor.fuel_cut_speed_rpm`` in ``hev.toml``, chosen by the bound on a 100 rpm grid
1100-2500: the overrun may drag the engine at its least-loss speed up to it, and the coast brakes
the car as the engine dragged there would, which the ISA regenerates; largest distance 6.03 ->
5.67 %), and the ECMS's s0 rule then gave 2.3 instead of 2.5. The baseline's did not move.

The hybrid's moved once more when its filter on the wheel-power demand that picks the engine
speed came down from 0.5 s (the baseline's) to 0.25 s (``supervisor.power_filter_s`` in
``hev.toml``, chosen by the bound on a 0.05 s grid 0.05-0.8: largest distance over the paper
cycles 5.69 -> 5.37 %, nearer on every one); the s0 rule still gives 2.3. The baseline's did not
move.

A change that moves these figures on purpose rewrites them here with its reason
(``python tests/test_paper_unchanged.py`` prints the current ones); anything else that moves
them beyond 1e-6 relative is a regression.
"""

from __future__ import annotations

import pprint
import warnings

import pytest
from numpy.testing import assert_allclose

import hevsim

PINNED = {
    "baseline/nedc": {
        "fuel_kg": 0.8189508555349334,
        "fuel_economy_km_per_l": 10.088241892483572,
        "speed_error_rms_km_h": 0.2810718325553361,
        "speed_error_peak_km_h": 1.756340167911931,
        "distance_km": 11.03040631334149,
        "audit_residual_fraction": -4.2801743449079045e-09,
        "accelerator_to_brake_switches": 61.0,
    },
    "baseline/ftp75": {
        "fuel_kg": 1.332006590762999,
        "fuel_economy_km_per_l": 9.99455697320669,
        "speed_error_rms_km_h": 0.4706200862168016,
        "speed_error_peak_km_h": 1.8313268088398253,
        "distance_km": 17.774119839876636,
        "audit_residual_fraction": -1.968196922697023e-08,
        "accelerator_to_brake_switches": 108.0,
    },
    "baseline/hwfet": {
        "fuel_kg": 1.0142813299610711,
        "fuel_economy_km_per_l": 12.190440549301536,
        "speed_error_rms_km_h": 0.28995351853487794,
        "speed_error_peak_km_h": 1.6844404403491626,
        "distance_km": 16.50805908298656,
        "audit_residual_fraction": -1.2323285271985938e-08,
        "accelerator_to_brake_switches": 14.0,
    },
    "baseline/jp1015": {
        "fuel_kg": 0.3321404564810251,
        "fuel_economy_km_per_l": 9.396776833226232,
        "speed_error_rms_km_h": 0.30592595967473724,
        "speed_error_peak_km_h": 1.0594415404551256,
        "distance_km": 4.166955603255116,
        "audit_residual_fraction": -5.117642228236973e-09,
        "accelerator_to_brake_switches": 50.0,
    },
    "hev/nedc": {
        "fuel_kg": 0.7610715975589786,
        "fuel_economy_km_per_l": 10.855235212582798,
        "speed_error_rms_km_h": 0.28151838350324554,
        "speed_error_peak_km_h": 1.755550263240275,
        "distance_km": 11.030188524858303,
        "audit_residual_fraction": -9.026347589770886e-10,
        "accelerator_to_brake_switches": 47.0,
        "soc_final": 0.6172634755219384,
        "soc_min": 0.530712539904056,
        "soc_max": 0.62420013710455,
        "fuel_economy_corrected_km_per_l": 10.901975878754394,
    },
    "hev/ftp75": {
        "fuel_kg": 1.1951366095256022,
        "fuel_economy_km_per_l": 11.140076279941225,
        "speed_error_rms_km_h": 0.4055772067974751,
        "speed_error_peak_km_h": 1.3689087477019493,
        "distance_km": 17.775584773118208,
        "audit_residual_fraction": -4.5254172985164365e-09,
        "accelerator_to_brake_switches": 64.0,
        "soc_final": 0.5803664921450276,
        "soc_min": 0.5325273479401976,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 11.092222641868156,
    },
    "hev/hwfet": {
        "fuel_kg": 1.013194568701073,
        "fuel_economy_km_per_l": 12.203441712972355,
        "speed_error_rms_km_h": 0.25658523200243444,
        "speed_error_peak_km_h": 1.2994453827894987,
        "distance_km": 16.507958428629784,
        "audit_residual_fraction": -3.493901530670614e-09,
        "accelerator_to_brake_switches": 8.0,
        "soc_final": 0.5867083819092056,
        "soc_min": 0.5307215049708237,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 12.166490205256745,
    },
    "hev/jp1015": {
        "fuel_kg": 0.2868299890418218,
        "fuel_economy_km_per_l": 10.878672179546342,
        "speed_error_rms_km_h": 0.30045972429322426,
        "speed_error_peak_km_h": 1.0630739727170877,
        "distance_km": 4.165993887915686,
        "audit_residual_fraction": -1.8405994983451153e-09,
        "accelerator_to_brake_switches": 31.0,
        "soc_final": 0.5830745602945995,
        "soc_min": 0.5425495848995675,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 10.695799898730174,
    },
}


def _summary(key: str) -> dict:
    vehicle, cycle = key.split("/")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return hevsim.simulate(vehicle, cycle).summary


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(PINNED))
def test_tables_7_to_9_as_pinned(key):
    summary = _summary(key)
    for name, pinned in PINNED[key].items():
        if name == "audit_residual_fraction":
            assert abs(summary[name]) < 1e-6, name
            continue
        assert_allclose(summary[name], pinned, rtol=1e-6, err_msg=f"{key}: {name}")


if __name__ == "__main__":  # the figures of the build as it stands, to paste above
    pprint.pprint(
        {k: {n: float(_summary(k)[n]) for n in v} for k, v in PINNED.items()},
        sort_dicts=False,
        width=100,
    )
