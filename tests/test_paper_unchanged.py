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
        "fuel_kg": 0.8188730714527517,
        "fuel_economy_km_per_l": 10.090215823198392,
        "speed_error_rms_km_h": 0.2819158903225132,
        "speed_error_peak_km_h": 1.7638161869234013,
        "distance_km": 11.031516719310577,
        "audit_residual_fraction": -4.8615106034870405e-09,
        "accelerator_to_brake_switches": 66.0,
    },
    "baseline/ftp75": {
        "fuel_kg": 1.3286697838582013,
        "fuel_economy_km_per_l": 10.020173398839407,
        "speed_error_rms_km_h": 0.46814833832356006,
        "speed_error_peak_km_h": 1.824622414323979,
        "distance_km": 17.77503554613839,
        "audit_residual_fraction": -2.0619834247877544e-08,
        "accelerator_to_brake_switches": 86.0,
    },
    "baseline/hwfet": {
        "fuel_kg": 1.004067234039668,
        "fuel_economy_km_per_l": 12.31454307459672,
        "speed_error_rms_km_h": 0.2909973076313547,
        "speed_error_peak_km_h": 1.6783515717653994,
        "distance_km": 16.508183182073,
        "audit_residual_fraction": -1.2117808774496498e-08,
        "accelerator_to_brake_switches": 14.0,
    },
    "baseline/jp1015": {
        "fuel_kg": 0.33513239681985724,
        "fuel_economy_km_per_l": 9.313961063378324,
        "speed_error_rms_km_h": 0.3050184541171884,
        "speed_error_peak_km_h": 1.0705774860582253,
        "distance_km": 4.1674367090211,
        "audit_residual_fraction": -5.859610296144606e-09,
        "accelerator_to_brake_switches": 68.0,
    },
    "hev/nedc": {
        "fuel_kg": 0.7576026594112724,
        "fuel_economy_km_per_l": 10.904881771075567,
        "speed_error_rms_km_h": 0.2795661526233602,
        "speed_error_peak_km_h": 1.7772012913375819,
        "distance_km": 11.030130080550542,
        "audit_residual_fraction": -1.4686216482834223e-09,
        "accelerator_to_brake_switches": 50.0,
        "soc_final": 0.6174039986591234,
        "soc_min": 0.5409148678833431,
        "soc_max": 0.6244306421903354,
        "fuel_economy_corrected_km_per_l": 10.958601387765485,
    },
    "hev/ftp75": {
        "fuel_kg": 1.1943931766614562,
        "fuel_economy_km_per_l": 11.147476761681865,
        "speed_error_rms_km_h": 0.40484381367921934,
        "speed_error_peak_km_h": 1.3695221948329426,
        "distance_km": 17.77632867976631,
        "audit_residual_fraction": -4.033577660756876e-09,
        "accelerator_to_brake_switches": 84.0,
        "soc_final": 0.5841020541307315,
        "soc_min": 0.5407308660514477,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 11.106341548398907,
    },
    "hev/hwfet": {
        "fuel_kg": 1.0075365304706274,
        "fuel_economy_km_per_l": 12.271998922493488,
        "speed_error_rms_km_h": 0.25848283036948655,
        "speed_error_peak_km_h": 1.267604398777263,
        "distance_km": 16.507993613228795,
        "audit_residual_fraction": -2.021492748288226e-09,
        "accelerator_to_brake_switches": 13.0,
        "soc_final": 0.5902936246837736,
        "soc_min": 0.5381572014701421,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 12.237856922543509,
    },
    "hev/jp1015": {
        "fuel_kg": 0.2874781061205888,
        "fuel_economy_km_per_l": 10.85330067599808,
        "speed_error_rms_km_h": 0.29376162379665677,
        "speed_error_peak_km_h": 1.085912963334225,
        "distance_km": 4.165669323755988,
        "audit_residual_fraction": -1.3167935254353659e-09,
        "accelerator_to_brake_switches": 37.0,
        "soc_final": 0.5917844854964579,
        "soc_min": 0.5515924938020833,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 10.7556903149229,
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
