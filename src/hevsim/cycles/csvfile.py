"""Read a drive cycle from a CSV file of time and speed (csv module and numpy only).

The format, as a user writes it::

    # Delivery route, logged 2024-05-02        <- optional; the first comment is the source
    time_s,speed_km_h,grade_percent
    0,0,0
    1,3.5,0.2
    ...

* One header row, comma-separated. Columns are found by name, case-insensitively; other columns
  are ignored.
* Time [s]: ``time_s``, ``t_s``, ``time``, ``t`` (or ``time [s]``). Strictly increasing, >= 0.
* Speed, with its unit in the name: ``speed_m_s``, ``speed_mps``, ``speed_km_h``, ``speed_kmh``,
  ``speed_kph``, ``speed_mph``, or bracketed, ``speed [km/h]``, ``speed (mph)``. A bare ``speed``
  takes its unit from the ``speed_unit`` argument. Speeds must be >= 0.
* Grade, optional: ``grade_rad`` or ``grade_percent`` (``grade_pct``, ``grade [%]``,
  ``grade [rad]``); positive uphill. Percent is rise over run: ``grade_rad = atan(p / 100)``.
* Ambient, optional, per point: temperature ``temperature_c`` or ``temperature_k``
  (``ambient_temperature_c``, ``temperature [°C]``, ``temperature [K]``), -40 to 55 °C; pressure
  ``pressure_kpa``, ``pressure_hpa``, ``pressure_mbar`` or ``pressure_pa`` (``ambient_`` before
  the name, or the unit in brackets, as for the others), 50 to 110 kPa. Either overrides the run's
  ambient (``SimulationConfig.ambient``) along the cycle, linear between points.
* Distance, optional: ``distance_m``, ``distance_km`` or ``distance_mi`` (``distance [km]``).
  When the file has one and an ambient column, the ambient is keyed on the distance driven
  (counted from the first row) instead of time: it follows the car's position along the route,
  also when the car falls behind the trace. The distance must not decrease; where it stands
  still (the car stopped), the last row of the stop holds. Without an ambient column the
  distance column is ignored, like any other.
* Lines starting with ``#`` and blank lines are skipped anywhere in the file. The first comment
  above the header, if any, is the cycle's ``source``.

Every problem raises :class:`~hevsim.errors.CycleFileError` with a message
``<file>:<line>: <what was expected>, got <what was found>``; lines are numbered from 1, as an
editor shows them.
"""

from __future__ import annotations

import csv
import math
import os
import re
from pathlib import Path

import numpy as np

from hevsim.cycles.cycle import DriveCycle, ambient_problem, trace_problem
from hevsim.errors import CycleFileError
from hevsim.units import M_S_PER_KM_H, M_S_PER_MPH

SPEED_UNITS_M_S: dict[str, float] = {"m/s": 1.0, "km/h": M_S_PER_KM_H, "mph": M_S_PER_MPH}
"""Accepted speed units and their value in [m/s]."""

_SPEED_UNIT_ALIASES = {
    "m/s": "m/s",
    "m_s": "m/s",
    "mps": "m/s",
    "km/h": "km/h",
    "km_h": "km/h",
    "kmh": "km/h",
    "kph": "km/h",
    "mph": "mph",
    "mi/h": "mph",
}
_GRADE_UNIT_ALIASES = {"rad": "rad", "percent": "%", "pct": "%", "%": "%"}
#: ambient temperature units: the offset to °C
_TEMPERATURE_UNITS_C = {"c": 0.0, "°c": 0.0, "degc": 0.0, "celsius": 0.0, "k": -273.15}
#: ambient pressure units: the factor to kPa
_PRESSURE_UNITS_KPA = {"kpa": 1.0, "pa": 1e-3, "hpa": 0.1, "mbar": 0.1, "bar": 100.0}
_TIME_UNITS = {None, "s"}
#: distance units: the factor to metres
_DISTANCE_UNITS_M = {"m": 1.0, "km": 1000.0, "mi": 1609.344, "mile": 1609.344, "miles": 1609.344}

_TIME_NAMES = "time_s, t_s, time, t or 'time [s]'"
_SPEED_NAMES = (
    "speed_m_s, speed_mps, speed_km_h, speed_kmh, speed_kph, speed_mph or 'speed [km/h]' style"
)
_GRADE_NAMES = "grade_rad, grade_percent, grade_pct, 'grade [%]' or 'grade [rad]'"
_TEMPERATURE_NAMES = "temperature_c, temperature_k, 'temperature [°C]' or 'temperature [K]'"
_PRESSURE_NAMES = "pressure_kpa, pressure_hpa, pressure_mbar, pressure_pa or 'pressure [kPa]'"
_DISTANCE_NAMES = "distance_m, distance_km, distance_mi or 'distance [km]'"
_EXAMPLE_HEADER = "'time_s,speed_km_h'"

# A column name: a base word, then optionally a unit after '_' or ' ', or in [] or ().
_COLUMN = re.compile(
    r"^(?P<base>[a-z]+)"
    r"(?:[_ ]+(?P<suffix>[^\s\[\]()]+)|\s*[\[(]\s*(?P<bracket>[^\])]*?)\s*[\])])?$"
)
_KINDS = {
    "time": "time",
    "t": "time",
    "speed": "speed",
    "grade": "grade",
    "temperature": "temperature",
    "pressure": "pressure",
    "distance": "distance",
}
_AMBIENT_PREFIX = re.compile(r"^ambient[_ ]+")


def normalise_speed_unit(unit: str) -> str | None:
    """Canonical speed unit (``"m/s"``, ``"km/h"``, ``"mph"``) for a spelling, or ``None``."""
    return _SPEED_UNIT_ALIASES.get(unit.strip().lower().replace(" ", ""))


def _classify(column: str) -> tuple[str, str | None] | None:
    """``(kind, unit)`` of a header name that looks like time, speed or grade, else ``None``."""
    m = _COLUMN.match(_AMBIENT_PREFIX.sub("", column.strip().lower()))
    if m is None or m["base"] not in _KINDS:
        return None
    unit = m["suffix"] or m["bracket"] or None
    return _KINDS[m["base"]], unit


class _Source:
    """Where lines come from, for messages: the file's name as the user gave it."""

    def __init__(self, label: str) -> None:
        self.label = label

    def error(self, line: int, message: str) -> CycleFileError:
        return CycleFileError(f"{self.label}:{line}: {message}")


def _find_columns(src: _Source, line: int, header: list[str], speed_unit: str | None):
    """Indices and units of the time, speed and grade columns, or a clear error."""
    if len(header) == 1:
        for sep, sep_name in ((";", "semicolons"), ("\t", "tabs")):
            if sep in header[0]:
                raise src.error(
                    line, f"expected columns separated by commas, found {sep_name}: {header[0]!r}"
                )
    chosen: dict[str, tuple[int, str | None]] = {}
    unknown: dict[str, tuple[str, str | None]] = {}  # kind -> (column, unit) not understood
    for i, column in enumerate(header):
        kind_unit = _classify(column)
        if kind_unit is None:
            continue
        kind, unit = kind_unit
        if kind == "time":
            canonical = "s"
            ok = unit in _TIME_UNITS
        elif kind == "speed":
            canonical = None if unit is None else normalise_speed_unit(unit)
            ok = unit is None or canonical is not None
        elif kind in ("temperature", "pressure", "distance"):
            units = {
                "temperature": _TEMPERATURE_UNITS_C,
                "pressure": _PRESSURE_UNITS_KPA,
                "distance": _DISTANCE_UNITS_M,
            }[kind]
            canonical = None if unit is None else unit.replace(" ", "")
            ok = canonical in units
        else:
            canonical = None if unit is None else _GRADE_UNIT_ALIASES.get(unit)
            ok = canonical is not None
        if not ok:
            unknown.setdefault(kind, (column, unit))
            continue
        if kind in chosen:
            first = header[chosen[kind][0]]
            raise src.error(
                line,
                f"expected one {kind} column, found two: {first!r} and {column!r}",
            )
        chosen[kind] = (i, canonical)

    found = ", ".join(repr(c) for c in header)
    if "time" not in chosen:
        if "time" in unknown:
            column, unit = unknown["time"]
            raise src.error(
                line,
                f"column {column!r}: expected time in seconds ({_TIME_NAMES}), got unit {unit!r}",
            )
        raise src.error(line, f"expected a time column named {_TIME_NAMES}; found columns {found}")
    if "speed" not in chosen:
        if "speed" in unknown:
            column, unit = unknown["speed"]
            accepted = ", ".join(SPEED_UNITS_M_S)
            raise src.error(
                line,
                f"column {column!r}: unknown speed unit {unit!r}; expected one of {accepted} "
                f"(column names {_SPEED_NAMES})",
            )
        raise src.error(
            line, f"expected a speed column named {_SPEED_NAMES}; found columns {found}"
        )
    if "grade" in unknown and "grade" not in chosen:
        column, unit = unknown["grade"]
        raise src.error(
            line,
            f"column {column!r}: expected a grade unit ({_GRADE_NAMES}), got "
            + ("no unit" if unit is None else f"unit {unit!r}"),
        )

    for kind, names in (("temperature", _TEMPERATURE_NAMES), ("pressure", _PRESSURE_NAMES)):
        if kind in unknown and kind not in chosen:
            column, unit = unknown[kind]
            raise src.error(
                line,
                f"column {column!r}: expected an ambient {kind} unit ({names}), got "
                + ("no unit" if unit is None else f"unit {unit!r}"),
            )

    has_ambient = "temperature" in chosen or "pressure" in chosen
    if has_ambient and "distance" in unknown and "distance" not in chosen:
        column, unit = unknown["distance"]
        raise src.error(
            line,
            f"column {column!r}: expected a distance unit ({_DISTANCE_NAMES}), got "
            + ("no unit" if unit is None else f"unit {unit!r}"),
        )
    distance = chosen.get("distance") if has_ambient else None

    speed_index, header_unit = chosen["speed"]
    if speed_unit is not None:
        option = normalise_speed_unit(speed_unit)
        if option is None:
            raise src.error(
                line,
                f"speed_unit={speed_unit!r} is not a speed unit; expected one of "
                + ", ".join(SPEED_UNITS_M_S),
            )
        if header_unit is not None and option != header_unit:
            raise src.error(
                line,
                f"column {header[speed_index]!r} is in {header_unit} but speed_unit="
                f"{speed_unit!r} was given; expected them to agree (or leave speed_unit out)",
            )
        header_unit = option
    if header_unit is None:
        raise src.error(
            line,
            f"column {header[speed_index]!r} gives no unit; expected a name with the unit "
            f"({_SPEED_NAMES}) or the speed_unit argument ('m/s', 'km/h' or 'mph')",
        )
    grade = chosen.get("grade")
    ambient = (chosen.get("temperature"), chosen.get("pressure"), distance)
    return chosen["time"][0], speed_index, header_unit, grade, ambient


def _number(src: _Source, line: int, column: str, text: str) -> float:
    """The finite number in one field, or an error naming the line and the column."""
    try:
        value = float(text)
    except ValueError:
        raise src.error(line, f"column {column!r}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise src.error(line, f"column {column!r}: expected a finite number, got {text!r}")
    return value


def parse_cycle_csv(
    text: str,
    label: str,
    *,
    speed_unit: str | None = None,
    name: str = "custom",
    source: str | None = None,
) -> DriveCycle:
    """Build a :class:`DriveCycle` from the text of a cycle CSV file.

    Parameters
    ----------
    text : str
        The file's contents.
    label : str
        How to name the file in error messages.
    speed_unit : str, optional
        Unit of a bare ``speed`` column: ``"m/s"``, ``"km/h"`` or ``"mph"``.
    name : str
        Name of the cycle.
    source : str, optional
        Provenance; by default the first comment above the header, or else ``label``.

    Raises
    ------
    hevsim.errors.CycleFileError
        With the file, the 1-based line and what was expected.
    """
    src = _Source(label)
    lines = text.split("\n")
    first_comment: str | None = None
    header: list[str] | None = None
    header_line = 0
    columns = None
    times: list[float] = []
    speeds: list[float] = []
    grades: list[float] = []
    ambient_values: tuple[list[float], list[float], list[float]] = ([], [], [])
    raw: list[tuple[str, str, str]] = []  # the text of each row's time, speed and grade
    line_of: list[int] = []

    for line_no, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comment = stripped.lstrip("#").strip()
            if header is None and first_comment is None and comment:
                first_comment = comment
            continue
        fields = [f.strip() for f in next(csv.reader([line]))]
        if header is None:
            header, header_line = fields, line_no
            columns = _find_columns(src, line_no, header, speed_unit)
            continue
        if len(fields) != len(header):
            raise src.error(
                line_no,
                f"expected {len(header)} fields ({', '.join(header)}), found {len(fields)}",
            )
        i_time, i_speed, _, grade, ambient = columns
        row = (fields[i_time], fields[i_speed], fields[grade[0]] if grade else "")
        times.append(_number(src, line_no, header[i_time], row[0]))
        speeds.append(_number(src, line_no, header[i_speed], row[1]))
        grades.append(_number(src, line_no, header[grade[0]], row[2]) if grade else 0.0)
        for values, chosen in zip(ambient_values, ambient, strict=True):
            if chosen is not None:
                values.append(_number(src, line_no, header[chosen[0]], fields[chosen[0]]))
        raw.append(row)
        line_of.append(line_no)

    if header is None:
        if first_comment is None and not any(line.strip() for line in lines):
            raise src.error(
                1, f"file is empty; expected a header row such as {_EXAMPLE_HEADER} and data"
            )
        last_line = max(i for i, line in enumerate(lines, start=1) if line.strip())
        raise src.error(
            last_line,
            f"no header row, only comments; expected a header row such as {_EXAMPLE_HEADER}",
        )

    i_time, i_speed, unit, grade, ambient = columns
    time_s = np.array(times, dtype=np.float64)
    speed_m_s = np.array(speeds, dtype=np.float64) * SPEED_UNITS_M_S[unit]
    grade_rad = None
    if grade is not None:
        grade_rad = np.array(grades, dtype=np.float64)
        if grade[1] == "%":
            grade_rad = np.arctan(grade_rad / 100.0)

    problem = trace_problem(time_s, speed_m_s, grade_rad)
    if problem is not None:
        index, field, expected = problem
        if index is None:
            raise src.error(
                line_of[-1] if line_of else header_line,
                f"expected at least two data rows, found {len(line_of)}",
            )
        col = {"time": i_time, "speed": i_speed, "grade": grade[0] if grade else None}[field]
        got = raw[index][("time", "speed", "grade").index(field)]
        if field == "speed":
            expected = f"a speed >= 0 {unit}"
        raise src.error(line_of[index], f"column {header[col]!r}: expected {expected}, got {got}")

    temperature_c, pressure_kpa, distance_m = _ambient_arrays(ambient, ambient_values)
    problem = ambient_problem(temperature_c, pressure_kpa)
    if problem is not None:
        index, field, expected = problem
        k = 0 if field == "temperature" else 1
        column = ambient[k]
        got = f"{ambient_values[k][index]:g}"
        converted = (temperature_c, pressure_kpa)[k][index]
        if float(got) != converted:  # a unit other than °C or kPa: say what it came to
            got += f" (= {converted:g} {'°C' if k == 0 else 'kPa'})"
        raise src.error(
            line_of[index], f"column {header[column[0]]!r}: expected {expected}, got {got}"
        )

    if distance_m is not None:
        column = header[ambient[2][0]]
        distance_m, temperature_c, pressure_kpa = _keyed_on_distance(
            src, line_of, column, distance_m, temperature_c, pressure_kpa
        )

    return DriveCycle(
        time_s=time_s,
        speed_m_s=speed_m_s,
        grade_rad=grade_rad,
        name=name,
        source=source if source is not None else (first_comment or label),
        ambient_temperature_c=temperature_c,
        ambient_pressure_kpa=pressure_kpa,
        ambient_distance_m=distance_m,
    )


def _keyed_on_distance(src: _Source, line_of, column: str, distance_m, temperature_c, pressure_kpa):
    """The ambient columns keyed on the distance column: counted from the first row, one point
    per distance (the last row of a stop), or an error naming the line where it goes back."""
    back = np.flatnonzero(np.diff(distance_m) < 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise src.error(
            line_of[i],
            f"column {column!r}: expected a distance >= {distance_m[i - 1]:g} (the distance "
            f"driven does not decrease), got {distance_m[i]:g}",
        )
    start_m = float(distance_m[0])
    distance_m = distance_m - start_m
    last = np.append(np.diff(distance_m) > 0.0, True)  # the last row of each stop
    if np.count_nonzero(last) < 2:
        raise src.error(
            line_of[-1],
            f"column {column!r}: expected the distance to grow along the file (it keys the "
            f"ambient columns), got {start_m:g} on every row",
        )

    def pick(arr):
        return None if arr is None else arr[last]

    return distance_m[last], pick(temperature_c), pick(pressure_kpa)


def _ambient_arrays(ambient, values) -> tuple[np.ndarray | None, ...]:
    """The ambient columns in °C and kPa, and their distance key in m (``None`` where the file
    has none)."""
    temperature, pressure, distance = ambient
    temperature_c = (
        None
        if temperature is None
        else np.array(values[0], dtype=np.float64) + _TEMPERATURE_UNITS_C[temperature[1]]
    )
    pressure_kpa = (
        None
        if pressure is None
        else np.array(values[1], dtype=np.float64) * _PRESSURE_UNITS_KPA[pressure[1]]
    )
    distance_m = (
        None
        if distance is None
        else np.array(values[2], dtype=np.float64) * _DISTANCE_UNITS_M[distance[1]]
    )
    return temperature_c, pressure_kpa, distance_m


def read_cycle_csv(
    path: str | os.PathLike, *, speed_unit: str | None = None, name: str | None = None
) -> DriveCycle:
    """Read a drive cycle from a CSV file (format in this module's docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    speed_unit : str, optional
        Unit of a bare ``speed`` column: ``"m/s"``, ``"km/h"`` or ``"mph"``.
    name : str, optional
        Name of the cycle; by default the file's stem.

    Raises
    ------
    hevsim.errors.CycleFileError
        If the file cannot be read or is not a valid cycle; the message names the file, the
        1-based line and what was expected.
    """
    path = Path(path)
    label = str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise CycleFileError(
            f"{label}: no such file; expected a CSV file of time and speed "
            f"(header such as {_EXAMPLE_HEADER}) or a built-in cycle name"
        ) from None
    except IsADirectoryError:
        raise CycleFileError(
            f"{label}: is a directory; expected a CSV file of time and speed"
        ) from None
    except OSError as exc:
        raise CycleFileError(f"{label}: cannot be read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise CycleFileError(
            f"{label}:{line}: expected UTF-8 text, got bytes that are not (a binary file?)"
        ) from None
    return parse_cycle_csv(
        text, label, speed_unit=speed_unit, name=name if name is not None else path.stem
    )
