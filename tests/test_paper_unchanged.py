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
        "fuel_kg": 0.82270156197319,
        "fuel_economy_km_per_l": 10.043338922351913,
        "speed_error_rms_km_h": 0.276103095800866,
        "speed_error_peak_km_h": 1.7582156327070437,
        "distance_km": 11.031602962409952,
        "audit_residual_fraction": -5.888874446952068e-09,
        "accelerator_to_brake_switches": 66.0,
    },
    "baseline/ftp75": {
        "fuel_kg": 1.3276694049564217,
        "fuel_economy_km_per_l": 10.028136786869974,
        "speed_error_rms_km_h": 0.45508886124818493,
        "speed_error_peak_km_h": 1.880495663976666,
        "distance_km": 17.77576822516056,
        "audit_residual_fraction": -1.6268289407349103e-08,
        "accelerator_to_brake_switches": 84.0,
    },
    "baseline/hwfet": {
        "fuel_kg": 1.0056198534212457,
        "fuel_economy_km_per_l": 12.29554507234994,
        "speed_error_rms_km_h": 0.2823420741319958,
        "speed_error_peak_km_h": 1.800729748868191,
        "distance_km": 16.50820324885296,
        "audit_residual_fraction": -7.791631001278726e-09,
        "accelerator_to_brake_switches": 14.0,
    },
    "baseline/jp1015": {
        "fuel_kg": 0.34688138404114144,
        "fuel_economy_km_per_l": 8.998460922575656,
        "speed_error_rms_km_h": 0.2978196353860975,
        "speed_error_peak_km_h": 1.047135530924807,
        "distance_km": 4.167421333862711,
        "audit_residual_fraction": -6.070170340519022e-09,
        "accelerator_to_brake_switches": 69.0,
    },
    "hev/nedc": {
        "fuel_kg": 0.7674616791383213,
        "fuel_economy_km_per_l": 10.765133379050333,
        "speed_error_rms_km_h": 0.28116073105043404,
        "speed_error_peak_km_h": 1.766786003799328,
        "distance_km": 11.030477088429851,
        "audit_residual_fraction": -1.620604698689491e-09,
        "accelerator_to_brake_switches": 54.0,
        "soc_final": 0.6241686494149686,
        "soc_min": 0.5513828651893368,
        "soc_max": 0.6316219572931404,
        "fuel_economy_corrected_km_per_l": 10.843762908892558,
    },
    "hev/ftp75": {
        "fuel_kg": 1.1998714085287938,
        "fuel_economy_km_per_l": 11.096423470076774,
        "speed_error_rms_km_h": 0.4033704067504848,
        "speed_error_peak_km_h": 1.392356191938677,
        "distance_km": 17.776076446826416,
        "audit_residual_fraction": -3.780624367564017e-09,
        "accelerator_to_brake_switches": 81.0,
        "soc_final": 0.5948677534280165,
        "soc_min": 0.5514261099536426,
        "soc_max": 0.6002704694800888,
        "fuel_economy_corrected_km_per_l": 11.077944532939991,
    },
    "hev/hwfet": {
        "fuel_kg": 1.0096927796075905,
        "fuel_economy_km_per_l": 12.245721894847106,
        "speed_error_rms_km_h": 0.2558237084639146,
        "speed_error_peak_km_h": 1.2256412783139994,
        "distance_km": 16.507899837529646,
        "audit_residual_fraction": -2.0985778348835094e-09,
        "accelerator_to_brake_switches": 13.0,
        "soc_final": 0.6043558031014583,
        "soc_min": 0.5500377714605815,
        "soc_max": 0.6052766886063339,
        "fuel_economy_corrected_km_per_l": 12.245705353171749,
    },
    "hev/jp1015": {
        "fuel_kg": 0.29514020501005367,
        "fuel_economy_km_per_l": 10.572801400855882,
        "speed_error_rms_km_h": 0.29725665667075907,
        "speed_error_peak_km_h": 1.066926888338108,
        "distance_km": 4.166166586087033,
        "audit_residual_fraction": -9.819784894072091e-10,
        "accelerator_to_brake_switches": 43.0,
        "soc_final": 0.5892578695975068,
        "soc_min": 0.5542186827402604,
        "soc_max": 0.6,
        "fuel_economy_corrected_km_per_l": 10.45264405546039,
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
