"""A drive cycle: reference speed (and optionally road grade) over time.

A :class:`DriveCycle` is a frozen, validated trace. Between its points the speed is linear in
time (the usual reading of a 1 Hz schedule), and every statistic below is computed on that
piecewise-linear trace. Arrays are stored as read-only float64 copies, so a cycle can be cached and
shared without anyone changing it under another's feet.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from hevsim.units import KM_H_PER_M_S

IDLE_SPEED_M_S = 0.1
"""Below this speed [m/s] the vehicle counts as idling (:attr:`DriveCycle.idle_fraction`)."""


AMBIENT_TEMPERATURE_RANGE_C = (-40.0, 55.0)
"""Ambient temperatures [°C] a run accepts (``sim.config.Ambient`` and a cycle's column)."""
AMBIENT_PRESSURE_RANGE_KPA = (50.0, 110.0)
"""Ambient pressures [kPa] a run accepts: sea level 101.3, about 54 at 5000 m."""


def distance_problem(distance_m: np.ndarray) -> tuple[int | None, str] | None:
    """First thing wrong with an ambient's distance key, or ``None``: ``(index, expected)``
    (index ``None`` when the key as a whole is at fault)."""
    if distance_m.size < 2:
        return None, f"at least two distance points, found {distance_m.size}"
    bad = np.flatnonzero(~np.isfinite(distance_m))
    if bad.size:
        return int(bad[0]), "a finite distance in metres"
    if distance_m[0] != 0.0:
        return 0, "0 m: the distance is counted from the start of the run"
    bad = np.flatnonzero(~(np.diff(distance_m) > 0.0))
    if bad.size:
        i = int(bad[0]) + 1
        return i, f"a distance greater than {distance_m[i - 1]:g} m (strictly increasing)"
    return None


def ambient_problem(
    temperature_c: np.ndarray | None, pressure_kpa: np.ndarray | None
) -> tuple[int, str, str] | None:
    """First ambient value out of range, or ``None``: ``(index, field, expected)`` with field
    ``"temperature"`` or ``"pressure"`` (as :func:`trace_problem`)."""
    for field, arr, (lo, hi), unit in (
        ("temperature", temperature_c, AMBIENT_TEMPERATURE_RANGE_C, "°C"),
        ("pressure", pressure_kpa, AMBIENT_PRESSURE_RANGE_KPA, "kPa"),
    ):
        if arr is None:
            continue
        bad = np.flatnonzero(~(np.isfinite(arr) & (arr >= lo) & (arr <= hi)))
        if bad.size:
            return int(bad[0]), field, f"an ambient {field} from {lo:g} to {hi:g} {unit}"
    return None


class CycleTimeShiftWarning(UserWarning):
    """A cycle's time did not start at 0 s and was shifted to start there (logged data)."""


def trace_problem(
    time_s: np.ndarray, speed_m_s: np.ndarray, grade_rad: np.ndarray | None
) -> tuple[int | None, str, str] | None:
    """First thing wrong with a trace, or ``None`` if it is a valid drive cycle.

    Shared by :class:`DriveCycle` and the CSV reader, which turn the answer into a message with
    an array index or a file line respectively.

    Parameters
    ----------
    time_s : numpy.ndarray
        Time [s], 1-D float.
    speed_m_s : numpy.ndarray
        Speed [m/s], 1-D float, same length.
    grade_rad : numpy.ndarray or None
        Road grade [rad], 1-D float, same length, or ``None``.

    Returns
    -------
    tuple or None
        ``(index, field, expected)``: the index of the first offending point (``None`` when the
        trace as a whole is at fault, e.g. too short), the field at fault (``"time"``,
        ``"speed"``, ``"grade"``) and what was expected there, in words.
    """
    n = time_s.size
    if n < 2:
        return None, "time", f"at least two points, found {n}"
    found: list[tuple[int, int, str, str]] = []  # (index, check order, field, expected)

    def first(bad: np.ndarray, order: int, field: str, expected: str, offset: int = 0) -> None:
        idx = np.flatnonzero(bad)
        if idx.size:
            found.append((int(idx[0]) + offset, order, field, expected))

    first(~np.isfinite(time_s), 0, "time", "a finite number of seconds")
    first(~np.isfinite(speed_m_s), 1, "speed", "a finite speed")
    if grade_rad is not None:
        first(~np.isfinite(grade_rad), 2, "grade", "a finite grade")
        first(np.abs(grade_rad) >= 0.5 * math.pi, 5, "grade", "a grade between -90 and 90 degrees")
    first(time_s < 0.0, 3, "time", "a time >= 0 s")
    first(speed_m_s < 0.0, 4, "speed", "a speed >= 0")
    steps = np.diff(time_s)
    bad_step = ~(steps > 0.0) & np.isfinite(steps)  # NaN steps are already reported above
    idx = np.flatnonzero(bad_step)
    if idx.size:
        i = int(idx[0]) + 1
        found.append(
            (i, 6, "time", f"a time greater than {time_s[i - 1]:g} s (strictly increasing)")
        )
    if not found:
        return None
    index, _, field, expected = min(found)
    return index, field, expected


def _as_trace_array(values, field: str, name: str) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)  # always a copy: the caller keeps its own array
    if arr.ndim != 1:
        raise ValueError(f"drive cycle {name!r}: {field} must be 1-D, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False, repr=False)
class DriveCycle:
    """Reference speed and road grade over time, linear between points.

    Parameters
    ----------
    time_s : numpy.ndarray
        Time of each point [s], strictly increasing, >= 0. A trace that starts later (logged
        data, e.g. 1000 s to 1060 s) is shifted to start at 0 s with a
        :class:`CycleTimeShiftWarning`, and the shift is kept in :attr:`time_shift_s` and in
        `source`: a run always starts at the cycle's first point, so the cycle shown and the
        cycle simulated are the same.
    speed_m_s : numpy.ndarray
        Reference vehicle speed [m/s], >= 0, same length as `time_s`.
    grade_rad : numpy.ndarray or None
        Road grade [rad] (positive uphill), same length, or ``None`` for a flat road.
    name : str
        Short name, e.g. ``"udds"``.
    source : str
        Where the trace comes from (standard, file, provenance).
    ambient_temperature_c : numpy.ndarray or None
        Ambient temperature [°C] at each point, or ``None``: the run's ambient
        (``SimulationConfig.ambient``) holds. When given it overrides the run's.
    ambient_pressure_kpa : numpy.ndarray or None
        Ambient pressure [kPa] at each point, or ``None`` (the run's).
    ambient_distance_m : numpy.ndarray or None
        ``None`` (the default): the ambient arrays are given at the `time_s` points. Otherwise
        the distance [m] driven, from 0 at the start, strictly increasing, at which each ambient
        value holds: the ambient then follows the car's position along a route (a pass's
        pressure, a valley's temperature) whether the car keeps to the trace or falls behind it,
        and holds at the last value beyond the last point. The ambient arrays then have one
        value per distance point.

    Notes
    -----
    The arrays are stored as read-only float64 copies. Cycles compare by identity (``==`` is
    ``is``); compare traces with :func:`numpy.array_equal` on the arrays.

    Statistics are those of the piecewise-linear trace through the points: distance is its
    exact integral (trapezoidal rule on the points), accelerations are the slopes of its
    segments, and :attr:`idle_fraction` measures the time the line spends below
    :data:`IDLE_SPEED_M_S`.
    """

    time_s: np.ndarray
    speed_m_s: np.ndarray
    grade_rad: np.ndarray | None = None
    name: str = "custom"
    source: str = ""
    ambient_temperature_c: np.ndarray | None = None
    ambient_pressure_kpa: np.ndarray | None = None
    ambient_distance_m: np.ndarray | None = None
    time_shift_s: float = dataclasses.field(default=0.0, init=False)
    """Time [s] subtracted from the given `time_s` so that the cycle starts at 0 s."""

    def __post_init__(self) -> None:
        time_s = _as_trace_array(self.time_s, "time_s", self.name)
        speed_m_s = _as_trace_array(self.speed_m_s, "speed_m_s", self.name)
        grade_rad = (
            None
            if self.grade_rad is None
            else _as_trace_array(self.grade_rad, "grade_rad", self.name)
        )
        ambient = {
            field: None
            if getattr(self, field) is None
            else _as_trace_array(getattr(self, field), field, self.name)
            for field in ("ambient_temperature_c", "ambient_pressure_kpa")
        }
        for field, arr in (("speed_m_s", speed_m_s), ("grade_rad", grade_rad)):
            if arr is not None and arr.size != time_s.size:
                raise ValueError(
                    f"drive cycle {self.name!r}: {field} has {arr.size} points, "
                    f"expected {time_s.size} (one per time_s point)"
                )
        distance_m = self._ambient_distance(ambient)
        key, n_key = (
            ("time_s", time_s.size)
            if distance_m is None
            else (
                "ambient_distance_m",
                distance_m.size,
            )
        )
        for field, arr in ambient.items():
            if arr is not None and arr.size != n_key:
                raise ValueError(
                    f"drive cycle {self.name!r}: {field} has {arr.size} points, "
                    f"expected {n_key} (one per {key} point)"
                )
        problem = trace_problem(time_s, speed_m_s, grade_rad)
        if problem is not None:
            index, field, expected = problem
            if index is None:
                raise ValueError(f"drive cycle {self.name!r}: expected {expected}")
            arr = {"time": time_s, "speed": speed_m_s, "grade": grade_rad}[field]
            unit = {"time": "_s", "speed": "_m_s", "grade": "_rad"}[field]
            raise ValueError(
                f"drive cycle {self.name!r}: {field}{unit}[{index}] = {float(arr[index])!r}, "
                f"expected {expected}"
            )
        bad = ambient_problem(*ambient.values())
        if bad is not None:
            index, field, expected = bad
            key = "ambient_temperature_c" if field == "temperature" else "ambient_pressure_kpa"
            raise ValueError(
                f"drive cycle {self.name!r}: {key}[{index}] = {float(ambient[key][index])!r}, "
                f"expected {expected}"
            )
        for field, arr in ambient.items():
            object.__setattr__(self, field, arr)
        object.__setattr__(self, "ambient_distance_m", distance_m)
        if time_s[0] > 0.0:
            shift = float(time_s[0])
            time_s = time_s - shift
            time_s[0] = 0.0
            time_s.setflags(write=False)
            note = f"time shifted by -{shift:g} s to start at 0 s"
            object.__setattr__(self, "time_shift_s", shift)
            object.__setattr__(self, "source", "; ".join(filter(None, (self.source, note))))
            warnings.warn(
                f"drive cycle {self.name!r}: time starts at {shift:g} s, not 0 s; {note} "
                f"(it runs {float(time_s[-1]):g} s)",
                CycleTimeShiftWarning,
                stacklevel=3,
            )
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "speed_m_s", speed_m_s)
        object.__setattr__(self, "grade_rad", grade_rad)

    def _ambient_distance(self, ambient: dict) -> np.ndarray | None:
        """The validated distance key of the ambient arrays, or ``None`` (keyed on time)."""
        if self.ambient_distance_m is None:
            return None
        distance_m = _as_trace_array(self.ambient_distance_m, "ambient_distance_m", self.name)
        if all(arr is None for arr in ambient.values()):
            raise ValueError(
                f"drive cycle {self.name!r}: ambient_distance_m is given without an ambient; "
                "expected ambient_temperature_c or ambient_pressure_kpa along it"
            )
        problem = distance_problem(distance_m)
        if problem is not None:
            index, expected = problem
            got = "" if index is None else f"[{index}] = {float(distance_m[index])!r}"
            raise ValueError(
                f"drive cycle {self.name!r}: ambient_distance_m{got}, expected {expected}"
            )
        return distance_m

    @property
    def ambient_key(self) -> str | None:
        """What the ambient arrays are keyed on: ``"time"``, ``"distance"``, or ``None`` when the
        cycle gives no ambient (the run's holds)."""
        if self.ambient_temperature_c is None and self.ambient_pressure_kpa is None:
            return None
        return "time" if self.ambient_distance_m is None else "distance"

    def ambient_ranges(self) -> dict[str, str]:
        """The range of each ambient column the cycle gives, as text: ``{"temperature":
        "-7 to 2 °C", "pressure": "95 to 101.3 kPa"}`` (a column it does not give is left out)."""
        ranges = {}
        for label, values, unit in (
            ("temperature", self.ambient_temperature_c, "°C"),
            ("pressure", self.ambient_pressure_kpa, "kPa"),
        ):
            if values is not None:
                ranges[label] = f"{min(values):g} to {max(values):g} {unit}"
        return ranges

    def with_ambient(
        self,
        *,
        temperature_c=None,
        pressure_kpa=None,
        distance_m=None,
    ) -> DriveCycle:
        """This trace with an ambient along it (replacing any it had).

        Parameters
        ----------
        temperature_c, pressure_kpa : array_like, optional
            Ambient temperature [°C] and pressure [kPa]; at least one. Each has one value per
            `time_s` point, or per `distance_m` point when that is given.
        distance_m : array_like, optional
            Distance driven [m], from 0, strictly increasing, that keys the ambient on the
            car's position instead of time (see `ambient_distance_m`).

        Returns
        -------
        DriveCycle
            A new cycle; this one is unchanged.
        """
        if temperature_c is None and pressure_kpa is None:
            raise ValueError(
                f"drive cycle {self.name!r}: with_ambient needs temperature_c or pressure_kpa"
            )
        along = "along distance" if distance_m is not None else "along time"
        return DriveCycle(
            time_s=self.time_s,
            speed_m_s=self.speed_m_s,
            grade_rad=self.grade_rad,
            name=self.name,
            source="; ".join(filter(None, (self.source, f"ambient given {along}"))),
            ambient_temperature_c=temperature_c,
            ambient_pressure_kpa=pressure_kpa,
            ambient_distance_m=distance_m,
        )

    def __repr__(self) -> str:
        return (
            f"DriveCycle(name={self.name!r}, points={self.time_s.size}, "
            f"duration_s={self.duration_s:g}, distance_km={self.distance_m / 1000.0:.3f})"
        )

    # --- statistics -----------------------------------------------------------------------

    @property
    def duration_s(self) -> float:
        """Duration [s]: last time minus first time."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance [m]: integral of the piecewise-linear speed trace (trapezoidal rule)."""
        return float(np.trapezoid(self.speed_m_s, self.time_s))

    @property
    def mean_speed_m_s(self) -> float:
        """Mean speed [m/s] over the whole cycle, idling included: distance / duration."""
        return self.distance_m / self.duration_s

    @property
    def max_speed_m_s(self) -> float:
        """Highest speed [m/s]."""
        return float(self.speed_m_s.max())

    @property
    def idle_fraction(self) -> float:
        """Share of the duration [-] during which the speed is below :data:`IDLE_SPEED_M_S`.

        Measured on the piecewise-linear trace, not by counting points: on a segment from
        speed ``a`` to ``b`` lasting ``dt``, the time below the threshold ``v0`` is ``dt`` if
        both ends are below it, 0 if neither is, and ``dt·(v0 − min(a, b)) / |b − a|`` if the
        line crosses it. So a 1 Hz launch from standstill to 1 m/s adds 0.1 s of idling.
        """
        a = self.speed_m_s[:-1]
        b = self.speed_m_s[1:]
        dt = np.diff(self.time_s)
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        below = np.where(
            hi < IDLE_SPEED_M_S,
            1.0,
            np.where(
                lo >= IDLE_SPEED_M_S,
                0.0,
                (IDLE_SPEED_M_S - lo) / np.where(hi > lo, hi - lo, 1.0),
            ),
        )
        return float(np.sum(below * dt) / self.duration_s)

    def _slopes_m_s2(self) -> np.ndarray:
        return np.diff(self.speed_m_s) / np.diff(self.time_s)

    @property
    def max_acceleration_m_s2(self) -> float:
        """Steepest rise [m/s²] between consecutive points; 0 if the speed never rises."""
        return max(float(self._slopes_m_s2().max()), 0.0)

    @property
    def max_deceleration_m_s2(self) -> float:
        """Steepest fall [m/s²] between consecutive points, as a positive number; 0 if none."""
        return max(float(-self._slopes_m_s2().min()), 0.0)

    def stats(self) -> dict[str, float]:
        """All statistics as plain floats, in SI and in km, km/h.

        Returns
        -------
        dict
            ``duration_s``, ``distance_m``, ``distance_km``, ``mean_speed_m_s``,
            ``mean_speed_km_h``, ``max_speed_m_s``, ``max_speed_km_h``, ``idle_fraction``,
            ``max_acceleration_m_s2``, ``max_deceleration_m_s2``.
        """
        distance_m = self.distance_m
        mean_m_s = distance_m / self.duration_s
        max_m_s = self.max_speed_m_s
        return {
            "duration_s": self.duration_s,
            "distance_m": distance_m,
            "distance_km": distance_m / 1000.0,
            "mean_speed_m_s": mean_m_s,
            "mean_speed_km_h": mean_m_s * KM_H_PER_M_S,
            "max_speed_m_s": max_m_s,
            "max_speed_km_h": max_m_s * KM_H_PER_M_S,
            "idle_fraction": self.idle_fraction,
            "max_acceleration_m_s2": self.max_acceleration_m_s2,
            "max_deceleration_m_s2": self.max_deceleration_m_s2,
        }

    # --- sampling -------------------------------------------------------------------------

    def speed_at(self, t_s):
        """Reference speed [m/s] at time(s) `t_s` [s], linear between points.

        Outside the cycle the first or last speed is held (:func:`numpy.interp`).
        """
        return np.interp(t_s, self.time_s, self.speed_m_s)

    def grade_at(self, t_s):
        """Road grade [rad] at time(s) `t_s` [s], linear between points; 0 on a flat cycle."""
        if self.grade_rad is None:
            return np.zeros_like(np.asarray(t_s, dtype=np.float64))[()]
        return np.interp(t_s, self.time_s, self.grade_rad)

    def resampled(self, dt_s: float) -> DriveCycle:
        """The same piecewise-linear trace sampled every `dt_s` [s] from its first time.

        Parameters
        ----------
        dt_s : float
            Sample interval [s], > 0.

        Returns
        -------
        DriveCycle
            Points at ``t0 + k·dt_s`` up to the end of the cycle. If the duration is not a
            whole number of intervals, the end point is kept too (the last interval is then
            shorter), so the duration is never changed. Where the original points are all on
            the new grid, distance and maxima are unchanged.
        """
        dt_s = float(dt_s)
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"resampled: dt_s must be a finite time > 0 s, got {dt_s!r}")
        t0 = float(self.time_s[0])
        t_end = float(self.time_s[-1])
        n = int(math.floor(self.duration_s / dt_s + 1e-9))
        time_s = t0 + dt_s * np.arange(n + 1)
        tol = 1e-9 * max(1.0, abs(t_end))
        if abs(time_s[-1] - t_end) <= tol:
            time_s[-1] = t_end
        else:
            time_s = np.append(time_s[time_s < t_end - tol], t_end)

        def along(arr):
            return None if arr is None else np.interp(time_s, self.time_s, arr)

        def ambient_along(arr):  # an ambient keyed on distance does not move with the time grid
            return arr if self.ambient_distance_m is not None else along(arr)

        return DriveCycle(
            time_s=time_s,
            speed_m_s=np.interp(time_s, self.time_s, self.speed_m_s),
            grade_rad=along(self.grade_rad),
            ambient_temperature_c=ambient_along(self.ambient_temperature_c),
            ambient_pressure_kpa=ambient_along(self.ambient_pressure_kpa),
            ambient_distance_m=self.ambient_distance_m,
            name=self.name,
            source="; ".join(filter(None, (self.source, f"resampled every {dt_s:g} s"))),
        )
