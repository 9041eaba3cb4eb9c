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
        "fuel_kg": 0.818873071452754,
        "fuel_economy_km_per_l": 10.090215823198365,
        "speed_error_rms_km_h": 0.28191589032251335,
        "speed_error_peak_km_h": 1.7638161869234523,
        "distance_km": 11.031516719310579,
        "audit_residual_fraction": -4.86150526394589e-09,
        "accelerator_to_brake_switches": 66.0,
    },
    "baseline/ftp75": {
        "fuel_kg": 1.3286697838582162,
        "fuel_economy_km_per_l": 10.020173398839296,
        "speed_error_rms_km_h": 0.4681483383235668,
        "speed_error_peak_km_h": 1.8246224143239853,
        "distance_km": 17.77503554613839,
        "audit_residual_fraction": -2.0619833984612027e-08,
        "accelerator_to_brake_switches": 86.0,
    },
    "baseline/hwfet": {
        "fuel_kg": 1.004067234039661,
        "fuel_economy_km_per_l": 12.31454307459681,
        "speed_error_rms_km_h": 0.29099730763135384,
        "speed_error_peak_km_h": 1.6783515717653963,
        "distance_km": 16.508183182073005,
        "audit_residual_fraction": -1.2117816264571829e-08,
        "accelerator_to_brake_switches": 14.0,
    },
    "baseline/jp1015": {
        "fuel_kg": 0.3351323968198586,
        "fuel_economy_km_per_l": 9.313961063378287,
        "speed_error_rms_km_h": 0.305018454117188,
        "speed_error_peak_km_h": 1.0705774860582253,
        "distance_km": 4.167436709021101,
        "audit_residual_fraction": -5.859606903975731e-09,
        "accelerator_to_brake_switches": 68.0,
    },
    "hev/nedc": {
        "fuel_kg": 0.7576026593497212,
        "fuel_economy_km_per_l": 10.904881771986114,
        "speed_error_rms_km_h": 0.27956615260304096,
        "speed_error_peak_km_h": 1.7772012913087025,
        "distance_km": 11.030130080575407,
        "audit_residual_fraction": -1.4689611204787871e-09,
        "accelerator_to_brake_switches": 50.0,
        "soc_final": 0.6174039986924899,
        "soc_min": 0.5409148681590135,
        "soc_max": 0.6244306422236927,
        "fuel_economy_corrected_km_per_l": 10.958601378968547,
    },
    "hev/ftp75": {
        "fuel_kg": 1.1943931796297513,
        "fuel_economy_km_per_l": 11.147476733936784,
        "speed_error_rms_km_h": 0.40484381367048855,
        "speed_error_peak_km_h": 1.369522194825742,
        "distance_km": 17.776328679700175,
        "audit_residual_fraction": -4.031025650236413e-09,
        "accelerator_to_brake_switches": 84.0,
        "soc_final": 0.5841020541055787,
        "soc_min": 0.5407308659938999,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 11.106341539619946,
    },
    "hev/hwfet": {
        "fuel_kg": 1.0075365304866257,
        "fuel_economy_km_per_l": 12.271998922339789,
        "speed_error_rms_km_h": 0.25848283036656644,
        "speed_error_peak_km_h": 1.2676043986609529,
        "distance_km": 16.507993613284167,
        "audit_residual_fraction": -2.021766322954823e-09,
        "accelerator_to_brake_switches": 13.0,
        "soc_final": 0.5902936247400572,
        "soc_min": 0.5381572013747811,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 12.237856922547289,
    },
    "hev/jp1015": {
        "fuel_kg": 0.2874781061205879,
        "fuel_economy_km_per_l": 10.853300675998112,
        "speed_error_rms_km_h": 0.29376162379665555,
        "speed_error_peak_km_h": 1.085912963334225,
        "distance_km": 4.165669323755986,
        "audit_residual_fraction": -1.3167924607683707e-09,
        "accelerator_to_brake_switches": 37.0,
        "soc_final": 0.5917844854964581,
        "soc_min": 0.551592493802083,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 10.755690315062147,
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
