"""The P2 hybrid (``explorer_hev``) against the EPA's measured fuel economy of the car it
models, beside the same car without its machine (``hevsim.vehicles.variants.without_machine``).

Run from the repository root::

    PYTHONPATH=src python benchmarks/p2_epa.py [--plot docs/img/explorer_hev_ftp75_k0.png]

Prints one table: per cycle the hybrid's fuel economy (as run, and SOC-corrected by the
J1711-style regression), its speed error, shifts per km and engine starts, the conventional
counterpart's economy, and the EPA record's figure where there is one. The EPA figures are
the test's unadjusted values (2022 test-car file, "EXPLORER HEV RWD", test vehicle NNA00004):
FTP 32.1 mpg (its two reported bags, read as the cold-start and the hot-start UDDS, 29.96 and
34.01 mpg) and HWFET 39.5 mpg. Nothing is tuned on them.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

#: EPA 2022 test-car file, EXPLORER HEV RWD, NNA00004 (tests NFMX10072228 and NFMX10072229) [mpg]
EPA_MPG = {"ftp75": 32.1, "udds": 34.01, "hwfet": 39.5}
EPA_NOTE = {"ftp75": "FTP (cold start)", "udds": "hot-start UDDS bag", "hwfet": "HWFET"}
CYCLES = ("ftp75", "udds", "hwfet", "wltc3b", "us06")


def plot_k0(path: Path, t0_s: float = 800.0, t1_s: float = 950.0) -> None:
    """Vehicle speed, the two shafts' speeds, K0's engagement and the mode over part of
    FTP-75: electric drive, starts through K0, hybrid drive, regeneration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import hevsim
    from hevsim.core import layout as L
    from hevsim.sim.config import SimulationConfig

    r = hevsim.simulate(
        "explorer_hev", "ftp75", SimulationConfig(on_trace_miss="ignore", log_interval_s=0.02)
    )
    t = r.time_s
    sel = (t >= t0_s) & (t <= t1_s)
    rpm = 60.0 / (2.0 * 3.141592653589793)
    fig, ax = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(t[sel], 3.6 * r["reference_speed_m_s"][sel], "k--", lw=1, label="cycle")
    ax[0].plot(t[sel], 3.6 * r["vehicle_speed_m_s"][sel], lw=1.2, label="vehicle")
    ax[0].set_ylabel("speed [km/h]")
    ax[1].plot(t[sel], rpm * r["engine_speed_rad_s"][sel], lw=1, label="machine shaft")
    ax[1].plot(t[sel], rpm * r["engine_shaft_speed_rad_s"][sel], lw=1, label="engine")
    ax[1].set_ylabel("[rpm]")
    ax[2].plot(t[sel], r["k0_engagement"][sel], lw=1, label="K0 engagement")
    ax[2].plot(t[sel], r["clutch_locked"][sel], lw=0.8, ls=":", label="K0 locked")
    ax[2].plot(t[sel], r["gear"][sel] / 10.0, lw=0.8, label="gear / 10")
    ax[2].set_ylabel("[-]")
    ax[3].plot(t[sel], r["isa_torque_n_m"][sel], lw=1, label="machine")
    ax[3].plot(t[sel], r["engine_torque_n_m"][sel], lw=1, label="engine")
    ax[3].set_ylabel("torque [N m]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.legend(loc="upper right", fontsize=8)
        a.grid(alpha=0.3)
    names = {L.MODE_ELECTRIC: "EV", L.MODE_CRANKING: "start", L.MODE_REGEN: "regen"}
    mode = r["mode"][sel]
    for code, label in names.items():
        share = 100.0 * (mode == code).mean()
        ax[0].plot([], [], " ", label=f"{label} {share:.0f} %")
    ax[0].legend(loc="upper right", fontsize=8)
    fig.suptitle("explorer_hev on FTP-75: electric drive, engine starts through K0, hybrid drive")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    print(f"wrote {path}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", type=Path, help="PNG of K0 and the shafts over FTP-75")
    args = parser.parse_args()
    if args.plot:
        plot_k0(args.plot)
    import hevsim
    from hevsim.sim.config import SimulationConfig
    from hevsim.units import km_per_l_to_mpg_us
    from hevsim.vehicles.variants import without_machine

    hybrid = hevsim.load_vehicle("explorer_hev")
    conventional = without_machine(hybrid)
    config = SimulationConfig(on_trace_miss="ignore")
    header = (
        f"{'cycle':8} {'HEV mpg':>8} {'corr.':>7} {'conv.':>7} {'gain %':>7} {'EPA':>6} "
        f"{'gap %':>6} {'err rms/peak km/h':>18} {'shifts/km':>9} {'starts':>6} {'SOC end':>7}"
    )
    print(header)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cycle in CYCLES:
            h = hevsim.simulate(hybrid, cycle, config).summary
            c = hevsim.simulate(conventional, cycle, config).summary
            corrected = km_per_l_to_mpg_us(h["fuel_economy_corrected_km_per_l"])
            gain = 100.0 * (corrected / c["fuel_economy_mpg_us"] - 1.0)
            epa = EPA_MPG.get(cycle)
            gap = f"{100.0 * (corrected / epa - 1.0):6.1f}" if epa else f"{'':6}"
            print(
                f"{cycle:8} {h['fuel_economy_mpg_us']:8.2f} {corrected:7.2f} "
                f"{c['fuel_economy_mpg_us']:7.2f} {gain:7.1f} {epa or '':>6} {gap} "
                f"{h['speed_error_rms_km_h']:8.2f} / {h['speed_error_peak_km_h']:5.2f}    "
                f"{h['shifts_per_km']:9.1f} {h['engine_starts']:6.0f} {h['soc_final']:7.3f}"
            )
    print("EPA figures:", ", ".join(f"{k}: {EPA_NOTE[k]}" for k in EPA_MPG))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
