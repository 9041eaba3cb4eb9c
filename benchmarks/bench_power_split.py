"""The power-split Prius (``prius``) against the EPA's test record of the 2022 Prius Eco and
against NREL FASTSim 3's 2016 Toyota Prius, on UDDS, HWFET and FTP-75; and the warm FTP-75
wall time of the architecture.

* **EPA**: the Eco's Tier 2 certification-fuel FTP and HWFET tests from
  ``/work/shared/reference/epa/test_cars_2022_dev.csv`` (means of the tests of test vehicle
  16-ZV2H). hevsim has no cold start, so its warm runs are set beside the hot-start figures:
  UDDS against bags 3 + 4 (the hot-start 505 s and the stabilised phase), FTP-75 against the
  FTP with bag 1 replaced by bag 3; the measured cold composite is printed too.
* **FASTSim 3** (``fastsim==3.1.0``, its ``2016_TOYOTA_Prius_Two.yaml`` with its own SOC
  balancing), run by ``--fastsim-python``; it is a different car file (1635 kg, its own road
  load), so the gap says how two models of the same class of car differ, not which is right.
* The forward fuel against a backward (quasi-static) calculation on the same maps and tables
  (``hevsim.architectures.power_split_backward``), both SOC-corrected.
* The road-load fit of the vehicle file: ``C_rr`` and ``C_d A`` by least squares of
  ``f0 + f2 v^2`` on the EPA's ``A + B v + C v^2`` over 0-130 km/h.

Nothing in ``prius.toml`` is tuned on these figures. Run from the repository root::

    PYTHONPATH=src python benchmarks/bench_power_split.py [--fastsim-python /work/fsvenv/bin/python]
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

EPA_CSV = Path("/work/shared/reference/epa/test_cars_2022_dev.csv")
LBF_N = 4.4482216152605
MPH_M_S = 0.44704
LB_KG = 0.45359237
#: FTP bag distances [mi] (40 CFR 86: bag 1 and 3 the first 505 s, bag 2 the rest of UDDS)
BAG_MI = {1: 3.59, 2: 3.91, 3: 3.59, 4: 3.91}

_FASTSIM = r"""
import json, warnings
warnings.simplefilter("ignore")
import fastsim as fsim
out = {}
for name in ("udds", "hwfet"):
    veh = fsim.Vehicle.from_resource("2016_TOYOTA_Prius_Two.yaml")
    cyc = fsim.Cycle.from_resource(name + ".csv")
    sd = fsim.SimDrive(veh, cyc)
    sd.walk()
    d = sd.to_pydict()
    fc = d["veh"]["pt_type"]["HEV"]["fc"]["state"]
    dist_m = d["veh"]["state"]["dist_meters"]
    fuel_j = fc["energy_fuel_joules"]
    # FASTSim's gasoline: 33.7 kWh per US gallon
    gal = fuel_j / (33.7 * 3.6e6)
    out[name] = {"mpg": dist_m / 1609.344 / gal, "distance_km": dist_m / 1000.0}
print(json.dumps(out))
"""


def epa_records(model: str = "PRIUS Eco") -> dict[str, float]:
    """Means of the Tier 2 FTP and HWFET tests of ``model`` (unadjusted mpg)."""
    rows = []
    with EPA_CSV.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            if (
                row["Represented Test Veh Model"] == model
                and row["Test Fuel Type Description"] == "Tier 2 Cert Gasoline"
            ):
                rows.append(row)
    ftp = [r for r in rows if r["Test Category"] == "FTP"]
    hwy = [r for r in rows if r["Test Category"] == "HWY"]

    def mean(rs, key):
        return float(np.mean([float(r[key]) for r in rs]))

    bags = {i: mean(ftp, f"FE Bag {i}") for i in (1, 2, 3, 4)}
    hot_udds = (BAG_MI[3] + BAG_MI[4]) / (BAG_MI[3] / bags[3] + BAG_MI[4] / bags[4])
    hot_ftp = (2 * BAG_MI[3] + BAG_MI[2]) / (2 * BAG_MI[3] / bags[3] + BAG_MI[2] / bags[2])
    first = ftp[0]
    return {
        "n_ftp_tests": len(ftp),
        "n_hwfet_tests": len(hwy),
        "ftp_composite_mpg": mean(ftp, "RND_ADJ_FE"),
        "ftp_bags_mpg": bags,
        "udds_hot_mpg": hot_udds,
        "ftp75_hot_mpg": hot_ftp,
        "hwfet_mpg": mean(hwy, "RND_ADJ_FE"),
        "etw_kg": float(first["Equivalent Test Weight (lbs.)"]) * LB_KG,
        "coef_a_lbf": float(first["Target Coef A (lbf)"]),
        "coef_b_lbf_mph": float(first["Target Coef B (lbf/mph)"]),
        "coef_c_lbf_mph2": float(first["Target Coef C (lbf/mph**2)"]),
    }


def road_load_fit(epa: dict, air_density_kg_m3: float = 1.2) -> dict[str, float]:
    """C_rr and C_d A of ``f0 + f2 v^2`` fitted to the EPA's A + B v + C v^2, 0-130 km/h."""
    v = np.linspace(0.0, 130.0 / 3.6, 131)
    vm = v / MPH_M_S
    force = epa["coef_a_lbf"] + epa["coef_b_lbf_mph"] * vm + epa["coef_c_lbf_mph2"] * vm**2
    force = force * LBF_N
    x = np.column_stack([np.ones_like(v), v**2])
    (f0, f2), *_ = np.linalg.lstsq(x, force, rcond=None)
    return {
        "crr": f0 / (epa["etw_kg"] * 9.80665),
        "cd_a_m2": 2.0 * f2 / air_density_kg_m3,
        "largest_relative_error": float(np.max(np.abs(x @ np.array([f0, f2]) - force) / force)),
    }


def hevsim_runs() -> dict:
    import hevsim
    from hevsim.architectures.power_split_backward import backward_fuel_corrected_kg

    warnings.simplefilter("ignore")
    vehicle = hevsim.load_vehicle("prius")
    cfg = hevsim.SimulationConfig(on_trace_miss="ignore")
    out = {}
    for cycle in ("udds", "hwfet", "ftp-75", "us06", "wltc3b"):
        s = hevsim.simulate("prius", cycle, cfg).summary
        out[cycle] = {
            "mpg_soc_corrected": s["fuel_economy_corrected_km_per_l"] * 2.352145833,
            "mpg_uncorrected": s["fuel_economy_mpg_us"],
            "soc_final": s["soc_final"],
            "speed_error_rms_km_h": s["speed_error_rms_km_h"],
            "speed_error_peak_km_h": s["speed_error_peak_km_h"],
            "engine_starts": s["engine_starts"],
            "engine_mean_efficiency": s["engine_mean_efficiency"],
            "audit_residual_fraction": s["audit_residual_fraction"],
            "fuel_corrected_kg": s["fuel_corrected_kg"],
        }
        if cycle in ("udds", "hwfet", "ftp-75"):
            cyc = hevsim.load_cycle(cycle)
            backward = backward_fuel_corrected_kg(vehicle, cyc.time_s, cyc.speed_m_s)
            out[cycle]["backward_fuel_corrected_kg"] = backward
            out[cycle]["forward_over_backward"] = s["fuel_corrected_kg"] / backward
    # warm FTP-75 wall time: compiled code loaded, one run without the SOC correction
    single = hevsim.SimulationConfig(soc_correction="none", on_trace_miss="ignore")
    hevsim.simulate("prius", "ftp-75", single)
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        hevsim.simulate("prius", "ftp-75", single)
        walls.append(time.perf_counter() - t0)
    out["warm_ftp75_wall_s"] = float(np.median(walls))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fastsim-python", default="/work/fsvenv/bin/python")
    args = ap.parse_args()
    epa = epa_records()
    fit = road_load_fit(epa)
    fastsim = {}
    if Path(args.fastsim_python).exists():
        done = subprocess.run(
            [args.fastsim_python, "-c", _FASTSIM], capture_output=True, text=True, check=False
        )
        fastsim = json.loads(done.stdout) if done.returncode == 0 else {"error": done.stderr[-500:]}
    runs = hevsim_runs()
    table = {
        "UDDS (hot)": (runs["udds"]["mpg_soc_corrected"], epa["udds_hot_mpg"],
                       fastsim.get("udds", {}).get("mpg")),
        "FTP-75 (hot)": (runs["ftp-75"]["mpg_soc_corrected"], epa["ftp75_hot_mpg"], None),
        "HWFET": (runs["hwfet"]["mpg_soc_corrected"], epa["hwfet_mpg"],
                  fastsim.get("hwfet", {}).get("mpg")),
    }  # fmt: skip
    print(json.dumps({"epa": epa, "road_load_fit": fit, "fastsim3": fastsim, "hevsim": runs},
                     indent=2, default=float))  # fmt: skip
    print(f"\n{'cycle':14s} {'hevsim':>8s} {'EPA':>8s} {'FASTSim':>8s}   mpg (US), unadjusted")
    for name, (ours, measured, fs) in table.items():
        fs_s = f"{fs:8.1f}" if fs else "       -"
        gap = 100 * (ours / measured - 1)
        print(f"{name:14s} {ours:8.1f} {measured:8.1f} {fs_s}   ({gap:+.0f} % vs EPA)")
    print(f"warm FTP-75 wall time: {runs['warm_ftp75_wall_s']:.2f} s")


if __name__ == "__main__":
    sys.exit(main())
