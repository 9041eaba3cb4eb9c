"""The component figures of the paper (Figs. 4–7) for one vehicle, written to a folder.

This is what ``hevsim maps`` draws: the maps the simulator actually uses, built from the
vehicle's parameters exactly as :func:`hevsim.simulate` builds them.

References
----------
B. Cho and N. D. Vaughan, "Dynamic simulation model of a hybrid powertrain and controller using
co-simulation — Part I: powertrain modelling", Int. J. Automotive Technology, §3.1–3.3,
Figs. 4–7.
"""

from __future__ import annotations

import os
from pathlib import Path

from hevsim.components.battery import BatteryParams
from hevsim.components.isa import IsaParams
from hevsim.reports.electric_plot import plot_battery, plot_isa_efficiency
from hevsim.reports.engine_plot import plot_bsfc_map, plot_engine_friction
from hevsim.reports.ivt_plot import plot_ivt_loss

# the cached builders pack() uses, so the figures show the kernel's own tables
from hevsim.sim import maps
from hevsim.vehicles import VehicleConfig, load_vehicle

__all__ = ["COMPONENT_FIGURE_NAMES", "write_component_figures"]

COMPONENT_FIGURE_NAMES = (
    "fig4_bsfc_map.png",
    "fig5_isa_efficiency.png",
    "fig6_battery.png",
    "fig7_ivt_loss.png",
    "fig_engine_friction.png",
)
"""File names written by :func:`write_component_figures`, in the order it returns them."""


def write_component_figures(
    vehicle: VehicleConfig | str | os.PathLike, out_dir: str | os.PathLike
) -> list[Path]:
    """Write the component figures of one vehicle as PNGs into ``out_dir``.

    Parameters
    ----------
    vehicle : VehicleConfig, or a built-in vehicle name (``"baseline"`` ...) or a TOML path
        The vehicle whose engine, ISA, battery and IVT are drawn.
    out_dir : str or os.PathLike
        Folder for the figures; created if missing. Existing figures of the same name are
        replaced atomically.

    Returns
    -------
    list of pathlib.Path
        In this order: ``fig4_bsfc_map.png`` (engine BSFC [g/kWh] over speed [rpm] × BMEP
        [bar], Fig. 4), ``fig5_isa_efficiency.png`` (ISA efficiency [%] incl. power electronics
        over speed [rpm] × torque [N·m], Fig. 5), ``fig6_battery.png`` (pack OCV [V] and
        internal resistance [Ω] against SOC [%], Fig. 6), ``fig7_ivt_loss.png`` (IVT loss
        torque [N·m] and efficiency [%] against ratio, Fig. 7) and ``fig_engine_friction.png``
        (FMEP [bar] against speed [rpm] with its terms).

    Raises
    ------
    hevsim.errors.VehicleFileError
        If ``vehicle`` names no built-in vehicle or its file is invalid.

    Notes
    -----
    All five figures are always written. A vehicle without the paper's ISA and battery (the
    baseline, or another architecture's vehicle) has no such machine or pack of its own, so
    Figs. 5 and 6 then show the paper's default ISA and battery (:class:`IsaParams()` and
    :class:`BatteryParams()`: §3.2 and Table 3), the ones the paper's HEV uses.

    The maps come from the same per-parameter-set cache as :func:`hevsim.simulate`, so they are
    exactly the tables the kernel interpolates.

    References
    ----------
    Cho & Vaughan, Part I, §3.1 (Fig. 4), §3.2 (Figs. 5, 6), §3.3 (Fig. 7).
    """
    if not isinstance(vehicle, VehicleConfig):
        vehicle = load_vehicle(vehicle)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # (a series hybrid is a hybrid without the paper's ISA and NiMH pack)
    isa_params = vehicle.isa if vehicle.isa is not None else IsaParams()
    battery_params = vehicle.battery if vehicle.battery is not None else BatteryParams()
    fig4, fig5, fig6, fig7, friction = (out / name for name in COMPONENT_FIGURE_NAMES)
    return [
        plot_bsfc_map(maps.engine_map(vehicle.engine), fig4),
        plot_isa_efficiency(maps.isa_map(isa_params), fig5),
        plot_battery(maps.battery_tables(battery_params), fig6),
        plot_ivt_loss(maps.ivt_map(vehicle.ivt), fig7),
        plot_engine_friction(vehicle.engine, friction),
    ]
