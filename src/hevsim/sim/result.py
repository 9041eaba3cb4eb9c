"""The result of a run: labelled time series with units, summary figures and the energy audit.

A result saves itself whole (``.hevsim``, :mod:`hevsim.sim.result_file`) and :func:`load_result`
reads it back; time-series exports (CSV, Parquet, MDF4) are :func:`hevsim.reports.export.save`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..core import layout as L
from ..errors import ResultFileError
from .result_file import RESULT_SUFFIX, read_result_file, save_result


@dataclass(frozen=True)
class Channel:
    """One logged signal: its name (unit in the name), unit and meaning."""

    name: str
    unit: str
    description: str


CHANNELS = tuple(Channel(*c) for c in L.LOG_CHANNELS)


@dataclass
class Result:
    """A simulated run.

    Attributes
    ----------
    data : dict of name -> np.ndarray, the logged channels (see :data:`CHANNELS`)
    summary : dict of figures (fuel economy, speed error, engine statistics, audit residual)
    audit : dict of energy-audit terms [J]
    status : dict of the kernel's counters (trace misses, solver steps, events)
    vehicle, cycle, config : what made the run
    warnings : messages of the run (trace misses)
    meta : where a loaded result came from (``hevsim_version``, ``created_utc``, ``file``)
    """

    data: dict[str, np.ndarray]
    summary: dict[str, float]
    audit: dict[str, float]
    status: dict[str, float]
    vehicle: Any
    cycle: Any
    config: Any
    warnings: list[str] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def channels(self) -> tuple[Channel, ...]:
        """The logged channels with their units (those the vehicle's architecture has)."""
        return tuple(c for c in CHANNELS if c.name in self.data)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def time_s(self) -> np.ndarray:
        """Log times [s]."""
        return self.data["time_s"]

    def to_dataframe(self):
        """The time series as a pandas DataFrame (one column per channel, names carry units)."""
        import pandas as pd

        return pd.DataFrame({c.name: self.data[c.name] for c in self.channels})

    def save(self, path: str | Path) -> Path:
        """Save the whole run to a ``.hevsim`` file, atomically; :func:`load_result` reads it.

        Parameters
        ----------
        path : str or pathlib.Path
            The file; its suffix must be ``.hevsim``. Replaced if it exists.

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        ResultFileError
            If the suffix is not ``.hevsim`` (a time-series export — ``.csv``, ``.parquet``,
            ``.mf4`` — is :func:`hevsim.reports.export.save`), or the file cannot be written.
        """
        target = Path(path)
        if target.suffix.lower() != RESULT_SUFFIX:
            raise ResultFileError(
                f"{target}: Result.save writes a whole result ({RESULT_SUFFIX}); for a "
                "time-series export (.csv, .parquet, .mf4) use "
                "hevsim.reports.export.save(result, path)"
            )
        return save_result(self, target)

    @property
    def hevsim_version(self) -> str:
        """Version of hevsim that made the run (the file's writer for a loaded result)."""
        if self.meta.get("hevsim_version"):
            return str(self.meta["hevsim_version"])
        return __version__

    def summary_rows(self) -> list[tuple[str, str, str]]:
        """(label, value, unit) rows for printing."""
        s = self.summary
        rows = []
        if hasattr(self.vehicle, "test_mass_kg"):
            # the mass the run was given, and the components' sum beside an override
            mass = f"{self.vehicle.test_mass_kg:.1f}"
            if self.vehicle.body.test_mass_kg is not None:
                mass += f" (override; components {self.vehicle.derived_test_mass_kg:.1f})"
            rows.append(("test mass", mass, "kg"))
        rows.append(("distance", f"{s['distance_km']:.3f}", "km"))
        start = self.config.initial_temperature_c
        air = self.config.ambient
        rows += [
            ("start", "hot (warm)" if start is None else f"cold, soaked at {start:g} °C", ""),
            ("ambient", _ambient_text(air, self.cycle), ""),
        ]
        if "fuel_kg" in s:
            rows += [
                ("fuel", f"{s['fuel_kg'] * 1000:.1f}", "g"),
                ("fuel volume", f"{s['fuel_l']:.3f}", "L"),
                ("fuel economy", f"{s['fuel_economy_km_per_l']:.2f}", "km/L"),
                ("fuel consumption", f"{s['fuel_l_per_100km']:.2f}", "L/100 km"),
                ("fuel economy (US)", f"{s['fuel_economy_mpg_us']:.1f}", "mpg"),
            ]
        if "energy_consumption_wh_per_km" in s:
            rows += [
                ("energy, at the battery", f"{s['energy_consumption_wh_per_km']:.1f}", "Wh/km"),
                (
                    "energy, at the battery",
                    f"{s['energy_consumption_kwh_per_100km']:.2f}",
                    "kWh/100 km",
                ),
                ("energy, at the wall", f"{s['wall_energy_wh_per_km']:.1f}", "Wh/km"),
                ("regenerated", f"{s['regenerated_kwh']:.3f}", "kWh"),
            ]
        rows += [
            ("speed error rms", f"{s['speed_error_rms_km_h']:.2f}", "km/h"),
            ("speed error peak", f"{s['speed_error_peak_km_h']:.2f}", "km/h"),
            ("time outside tolerance", f"{s['trace_miss_time_s']:.2f}", "s"),
        ]
        if "accelerator_to_brake_switches" in s:  # results saved before the coast band lack it
            rows += [
                ("accelerator-to-brake switches", f"{s['accelerator_to_brake_switches']:.0f}", ""),
                (
                    "braking while the powertrain drives",
                    f"{s['brake_energy_while_driving_j'] / 1e6:.3f}",
                    "MJ",
                ),
            ]
        if "fuel_kg" in s:
            rows += [
                ("engine mean efficiency", f"{100 * s['engine_mean_efficiency']:.1f}", "%"),
                ("engine fuelled time", f"{s['engine_fuelled_time_s']:.1f}", "s"),
                ("fuel-cut time", f"{s['fuel_cut_time_s']:.1f}", "s"),
            ]
        if "shifts_per_km" in s:  # a stepped gearbox
            rows.append(
                ("gear shifts", f"{s['gear_shifts']:.0f} ({s['shifts_per_km']:.1f}/km)", "")
            )
        if "k0_locks" in s:  # a P2 hybrid: starts through its disconnect clutch
            rows.append(
                ("engine starts, K0 locks", f"{s['engine_starts']:.0f}, {s['k0_locks']:.0f}", "")
            )
        source = "fuel" if "fuel_kg" in s else "battery energy"
        rows.append(
            ("audit residual", f"{100 * s['audit_residual_fraction']:.4f}", f"% of {source}")
        )
        if "soc_initial" in s:
            rows += [
                (
                    "SOC initial / final",
                    f"{100 * s['soc_initial']:.1f} / {100 * s['soc_final']:.1f}",
                    "%",
                ),
                ("SOC min / max", f"{100 * s['soc_min']:.1f} / {100 * s['soc_max']:.1f}", "%"),
            ]
            if "fuel_economy_corrected_km_per_l" in s:
                rows.append(
                    (
                        "fuel economy, SOC-corrected",
                        f"{s['fuel_economy_corrected_km_per_l']:.2f}",
                        "km/L",
                    )
                )
        rows.append(("wall time, main run", f"{s['wall_time_s']:.3f}", "s"))
        return rows


def finite_or_nan(x: float) -> float:
    """``x`` if finite, else NaN (for summary figures of degenerate runs)."""
    return x if math.isfinite(x) else float("nan")


def load_result(path: str | os.PathLike) -> Result:
    """Read a result file written by :meth:`Result.save` (``hevsim run --out run.hevsim``).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.hevsim`` file.

    Returns
    -------
    Result
        The time series, summary, audit, status and warnings of the run, with the
        :class:`~hevsim.VehicleConfig`, :class:`~hevsim.DriveCycle` and
        :class:`~hevsim.SimulationConfig` that made it. ``result.meta`` holds
        ``hevsim_version`` (of the writer), ``created_utc``, ``format_version`` and ``file``.

    Raises
    ------
    ResultFileError
        If the file is missing, not a result file (CSV, Parquet, MDF or anything else), damaged
        or truncated, or from a newer format version; the message names the file and the fault.
    """
    return Result(**read_result_file(path, CHANNELS))


def _ambient_text(air, cycle) -> str:
    """The run's ambient: the configured one, or the range a cycle file gave per time or
    distance."""
    shown = {"temperature": f"{air.temperature_c:g} °C", "pressure": f"{air.pressure_kpa:g} kPa"}
    if cycle is not None and cycle.ambient_key is not None:
        by = "cycle file" if cycle.ambient_key == "time" else "cycle file, along distance"
        shown.update({k: f"{v} ({by})" for k, v in cycle.ambient_ranges().items()})
    return f"{shown['temperature']}, {shown['pressure']}"
