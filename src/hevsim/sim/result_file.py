"""Saved results: the ``.hevsim`` file that :meth:`hevsim.Result.save` (and ``hevsim run --out``)
writes and :func:`hevsim.load_result` reads.

A result file holds everything :func:`hevsim.simulate` returned and everything that made the run,
so that ``hevsim report`` and ``hevsim plot`` can work from it on another machine, later, without
simulating again.

File format (``format = "hevsim-result"``, ``format_version = 1``)
------------------------------------------------------------------
A ZIP archive (deflate-compressed; any unzip tool opens it) with these members:

``manifest.json`` (first member)
    UTF-8, strict JSON::

        {"format": "hevsim-result", "format_version": 1, "hevsim_version": "0.1.0",
         "created_utc": "2025-01-01T12:00:00Z",
         "vehicle": {...},      # VehicleConfig.model_dump(mode="json"), the whole vehicle
         "config": {...},       # SimulationConfig.model_dump(mode="json")
         "cycle": {"name": "ftp75", "source": "...", "points": 1875, "has_grade": false,
                   "ambient": [], "ambient_points": 0},
         "channels": [{"name": "time_s", "unit": "s", "description": "...",
                       "member": "data/time_s.npy"}, ...],
         "summary": {...}, "audit": {...}, "status": {...},   # name -> number
         "warnings": ["..."],
         "samples": 6601,       # length of every data/ array
         "digest": {"algorithm": "sha256", "value": "..."}}

    ``digest`` is the SHA-256 of every stored array (``data/`` in channel order, then
    ``cycle/``, each as its name and its float64 little-endian bytes) and of ``summary``,
    ``audit`` and ``status`` as canonical JSON: a loaded result whose summary or data were edited
    after saving is refused. Readers also check, before decompressing anything, that each
    member's size fits the array length the manifest gives (a ZIP bomb is refused unread), and
    that each array's shape is the one the manifest gives.

    Non-finite numbers in ``summary``, ``audit`` and ``status`` are written as the strings
    ``"nan"``, ``"inf"`` and ``"-inf"`` (JSON has no such numbers).
``data/<channel>.npy``
    One logged channel each (:data:`hevsim.sim.result.CHANNELS`): a 1-D float64 NumPy array,
    all of the same length; names carry the unit (``vehicle_speed_m_s``), ``unit`` repeats it.
``cycle/time_s.npy``, ``cycle/speed_m_s.npy`` and, on a graded cycle, ``cycle/grade_rad.npy``
    The drive cycle's points [s], [m/s], [rad].
``cycle/ambient_temperature_c.npy``, ``cycle/ambient_pressure_kpa.npy``,
``cycle/ambient_distance_m.npy``
    The cycle's ambient, when it gives one (listed in the manifest's ``cycle.ambient``, each of
    ``cycle.ambient_points`` values): [°C], [kPa], and the distance [m] it is keyed on when it
    follows the car's position rather than time.

Readers refuse (:class:`hevsim.errors.ResultFileError`, naming the file) anything that is not a
ZIP archive, lacks the manifest or the format tag, was written by a newer format version, fails
its CRC (damaged or truncated), or whose arrays, vehicle or configuration do not validate.
Files are written atomically (:func:`atomic_output`): a temporary file in the same folder is
moved over the target only when complete, and removed on any error.

This module knows the file, not the :class:`~hevsim.Result`: :func:`save_result` reads a
result's attributes and :func:`read_result_file` returns the fields to build one, so that
:mod:`hevsim.sim.result` imports this module and not the other way round. Time-series exports
(CSV, Parquet, MDF4) are :mod:`hevsim.reports.export`'s.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import zipfile
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..cycles import DriveCycle
from ..errors import ResultFileError
from ..fileio import atomic_output
from ..vehicles import VehicleConfig
from .config import SimulationConfig

__all__ = [
    "FORMAT_TAG",
    "FORMAT_VERSION",
    "MANIFEST",
    "RESULT_SUFFIX",
    "read_result_file",
    "save_result",
]

FORMAT_TAG = "hevsim-result"
"""Value of ``manifest.json["format"]`` in every result file."""

FORMAT_VERSION = 1
"""Version of the layout above; readers accept this version and older ones."""

MANIFEST = "manifest.json"
RESULT_SUFFIX = ".hevsim"


def _encode_number(x: float) -> float | str:
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _encode_numbers(d: dict[str, float]) -> dict[str, float | str]:
    return {str(k): _encode_number(v) for k, v in d.items()}


def _decode_numbers(d: Any, what: str, path: Path) -> dict[str, float]:
    if not isinstance(d, dict):
        raise ResultFileError(f"{path}: manifest {what!r} is not a table of numbers")
    out = {}
    for k, v in d.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise ResultFileError(f"{path}: manifest {what}[{k!r}] = {v!r} is not a number")
        try:
            out[k] = float(v)
        except ValueError:
            raise ResultFileError(
                f"{path}: manifest {what}[{k!r}] = {v!r} is not a number"
            ) from None
    return out


def _npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr, dtype=np.float64), allow_pickle=False)
    return buf.getvalue()


MAX_MANIFEST_BYTES = 16 * 2**20
"""Largest ``manifest.json`` a reader decompresses [bytes]."""

_NPY_HEADER_MAX_BYTES = 4096  # an .npy header of a 1-D float64 array is 128 bytes


def _digest(arrays: list[tuple[str, np.ndarray]], summary, audit, status) -> str:
    """SHA-256 of the stored arrays and of the summary, audit and status (see module docs)."""
    h = hashlib.sha256()
    for name, arr in arrays:
        h.update(name.encode("utf-8") + b"\0")
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    tables = {"summary": summary, "audit": audit, "status": status}
    h.update(json.dumps(tables, sort_keys=True, allow_nan=False).encode("utf-8"))
    return h.hexdigest()


def save_result(result, path: str | os.PathLike) -> Path:
    """Write ``result`` to a ``.hevsim`` result file (format in the module docstring), atomically.

    Parameters
    ----------
    result : hevsim.Result
        A run from :func:`hevsim.simulate` or :func:`hevsim.load_result`; its ``channels``
        are written in that order.
    path : str or os.PathLike
        The file to write (any suffix; ``.hevsim`` is the convention). Replaced if it exists.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ResultFileError
        If the result cannot be serialised (the message names the file); nothing is left behind.
    """
    target = Path(path)
    channels = tuple(result.channels)
    cycle = result.cycle
    listed = []
    for c in channels:
        listed.append(
            {
                "name": c.name,
                "unit": c.unit,
                "description": c.description,
                "member": f"data/{c.name}.npy",
            }
        )
    manifest = {
        "format": FORMAT_TAG,
        "format_version": FORMAT_VERSION,
        "hevsim_version": __version__,
        "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "vehicle": result.vehicle.model_dump(mode="json"),
        "config": result.config.model_dump(mode="json"),
        "cycle": {
            "name": cycle.name,
            "source": cycle.source,
            "points": int(cycle.time_s.size),
            "has_grade": cycle.grade_rad is not None,
            "ambient": [name for name, _ in _cycle_ambient(cycle)],
            "ambient_points": _ambient_points(cycle),
        },
        "channels": listed,
        "summary": _encode_numbers(result.summary),
        "audit": _encode_numbers(result.audit),
        "status": _encode_numbers(result.status),
        "warnings": [str(w) for w in result.warnings],
        "samples": int(np.asarray(result.data["time_s"]).size),
    }
    manifest["digest"] = {
        "algorithm": "sha256",
        "value": _digest(
            _stored_arrays(result.data, cycle, result.channels),
            manifest["summary"],
            manifest["audit"],
            manifest["status"],
        ),
    }
    try:
        text = json.dumps(manifest, indent=1, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ResultFileError(f"{target}: the result cannot be written as JSON: {exc}") from exc
    with atomic_output(target) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(MANIFEST, text)
            for c in channels:
                zf.writestr(f"data/{c.name}.npy", _npy_bytes(result.data[c.name]))
            zf.writestr("cycle/time_s.npy", _npy_bytes(cycle.time_s))
            zf.writestr("cycle/speed_m_s.npy", _npy_bytes(cycle.speed_m_s))
            if cycle.grade_rad is not None:
                zf.writestr("cycle/grade_rad.npy", _npy_bytes(cycle.grade_rad))
            for name, arr in _cycle_ambient(cycle):
                zf.writestr(f"cycle/{name}.npy", _npy_bytes(arr))
    return target


_AMBIENT_FIELDS = ("ambient_temperature_c", "ambient_pressure_kpa", "ambient_distance_m")


def _cycle_ambient(cycle) -> list[tuple[str, np.ndarray]]:
    """The cycle's ambient arrays a result file stores (none for most cycles)."""
    return [
        (name, getattr(cycle, name))
        for name in _AMBIENT_FIELDS
        if getattr(cycle, name, None) is not None
    ]


def _ambient_points(cycle) -> int:
    arrays = _cycle_ambient(cycle)
    return int(arrays[0][1].size) if arrays else 0


def _stored_arrays(data, cycle, channels) -> list[tuple[str, np.ndarray]]:
    """The arrays a result file stores, by member name, in the order of the digest."""
    arrays = [(f"data/{c.name}.npy", np.asarray(data[c.name])) for c in channels]
    arrays += [("cycle/time_s.npy", cycle.time_s), ("cycle/speed_m_s.npy", cycle.speed_m_s)]
    if cycle.grade_rad is not None:
        arrays.append(("cycle/grade_rad.npy", cycle.grade_rad))
    arrays += [(f"cycle/{name}.npy", arr) for name, arr in _cycle_ambient(cycle)]
    return arrays


def _read_member(zf: zipfile.ZipFile, name: str, path: Path, max_bytes: int | None = None) -> bytes:
    try:
        if max_bytes is not None:
            size = zf.getinfo(name).file_size  # from the central directory; zipfile holds
            if size > max_bytes:  # the inflated stream to it (and fails the CRC past it)
                raise ResultFileError(
                    f"{path}: member {name!r} would inflate to {size} bytes, more than the "
                    f"{max_bytes} its manifest allows; refused unread (damaged or a ZIP bomb?)"
                )
        return zf.read(name)
    except KeyError:
        raise ResultFileError(f"{path}: damaged result file, member {name!r} is missing") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise ResultFileError(
            f"{path}: damaged or truncated result file, cannot read {name!r}: {exc}"
        ) from exc
    except Exception as exc:  # zlib.error and friends from a corrupt deflate stream
        raise ResultFileError(
            f"{path}: damaged or truncated result file, cannot read {name!r}: {exc}"
        ) from exc


def _read_array(
    zf: zipfile.ZipFile, name: str, path: Path, length: int | None = None
) -> np.ndarray:
    """One stored 1-D array; with `length`, its member size and shape are checked first."""
    max_bytes = None if length is None else 8 * length + _NPY_HEADER_MAX_BYTES
    raw = _read_member(zf, name, path, max_bytes)
    try:
        arr = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise ResultFileError(f"{path}: {name!r} is not a NumPy array: {exc}") from exc
    if arr.ndim != 1 or arr.dtype.kind not in "fiu":
        raise ResultFileError(
            f"{path}: {name!r} should be a 1-D numeric array, found shape {arr.shape} "
            f"of {arr.dtype}"
        )
    if length is not None and arr.size != length:
        raise ResultFileError(f"{path}: {name!r} has {arr.size} values, its manifest says {length}")
    return arr.astype(np.float64)


def _manifest_length(manifest: dict[str, Any], key: str, path: Path) -> int | None:
    """A non-negative integer length from the manifest, ``None`` if absent (older files)."""
    value = manifest.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ResultFileError(f"{path}: manifest {key!r} = {value!r} is not a count")
    return value


def _check_summary(manifest, data, cycle_arrays, path: Path) -> None:
    """Refuse a file whose summary or data no longer match what was saved."""
    from ..sim.result import CHANNELS

    stored = manifest.get("digest")
    if stored is not None:
        if not isinstance(stored, dict) or stored.get("algorithm") != "sha256":
            raise ResultFileError(f"{path}: manifest 'digest' = {stored!r} is not a sha256 digest")
        arrays = [(f"data/{c.name}.npy", data[c.name]) for c in CHANNELS if c.name in data]
        arrays += cycle_arrays
        value = _digest(arrays, manifest["summary"], manifest["audit"], manifest["status"])
        if value != stored.get("value"):
            raise ResultFileError(
                f"{path}: the summary or data do not match the digest saved with them; the "
                "file was edited or damaged after it was written (refused)"
            )
    s = manifest["summary"]
    try:  # also for older files without a digest: the economy is distance over fuel
        fe, dist, fuel_l = (float(s[k]) for k in ("fuel_economy_km_per_l", "distance_km", "fuel_l"))
    except (KeyError, TypeError, ValueError):
        return
    if fuel_l > 0 and math.isfinite(fe) and not math.isclose(fe, dist / fuel_l, rel_tol=1e-9):
        raise ResultFileError(
            f"{path}: summary fuel economy {fe:g} km/L does not match its distance / fuel "
            f"({dist / fuel_l:g} km/L); the file was edited or damaged (refused)"
        )


def _read_manifest(zf: zipfile.ZipFile, path: Path) -> dict[str, Any]:
    if MANIFEST not in zf.namelist():
        raise ResultFileError(
            f"{path}: not a hevsim result file (a ZIP archive without {MANIFEST})"
        )
    raw = _read_member(zf, MANIFEST, path, MAX_MANIFEST_BYTES)
    try:
        manifest = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultFileError(
            f"{path}: damaged result file, {MANIFEST} is not JSON: {exc}"
        ) from exc
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT_TAG:
        raise ResultFileError(
            f"{path}: not a hevsim result file ({MANIFEST} has no format tag {FORMAT_TAG!r})"
        )
    version = manifest.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise ResultFileError(f"{path}: format_version {version!r} is not a positive integer")
    if version > FORMAT_VERSION:
        raise ResultFileError(
            f"{path}: written in result format {version} by hevsim "
            f"{manifest.get('hevsim_version', '?')}; this hevsim reads up to {FORMAT_VERSION}"
        )
    for key in ("vehicle", "config", "cycle", "channels", "summary", "audit", "status"):
        if key not in manifest:
            raise ResultFileError(f"{path}: damaged result file, {MANIFEST} lacks {key!r}")
    return manifest


def read_result_file(path: str | os.PathLike, channels: Sequence[Any]) -> dict[str, Any]:
    """Read a result file written by :func:`save_result`: the fields of a
    :class:`~hevsim.Result` (:func:`hevsim.load_result` builds it).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.hevsim`` file.
    channels : sequence of hevsim.sim.result.Channel
        The channels a result has; each must be in the file.

    Returns
    -------
    dict
        ``data`` (channel name -> array, in the order of ``channels``), ``summary``, ``audit``,
        ``status``, ``warnings``, and the ``vehicle`` (:class:`~hevsim.VehicleConfig`),
        ``cycle`` (:class:`~hevsim.DriveCycle`) and ``config``
        (:class:`~hevsim.SimulationConfig`) that made the run; ``meta`` holds
        ``hevsim_version`` (of the writer), ``created_utc``, ``format_version`` and ``file``.

    Raises
    ------
    ResultFileError
        If the file is missing, not a result file (CSV, Parquet, MDF or anything else), damaged
        or truncated, or from a newer format version; the message names the file and the fault.
    """
    p = Path(path)
    if not p.is_file():
        raise ResultFileError(f"{p}: no such result file")
    try:
        zf = zipfile.ZipFile(p)
    except (zipfile.BadZipFile, EOFError, OSError) as exc:
        hint = _foreign_hint(p)
        raise ResultFileError(
            f"{p}: not a hevsim result file ({hint or 'not a ZIP archive'})"
            if hint != _TRUNCATED
            else f"{p}: damaged or truncated result file ({hint})"
        ) from exc
    with zf:
        manifest = _read_manifest(zf, p)
        listed = manifest["channels"]
        if not isinstance(listed, list):
            raise ResultFileError(f"{p}: damaged result file, 'channels' is not a list")
        members = {}
        for entry in listed:
            if not isinstance(entry, dict) or not {"name", "member"} <= entry.keys():
                raise ResultFileError(f"{p}: damaged result file, bad channel entry {entry!r}")
            members[entry["name"]] = entry["member"]
        # a result holds the channels of its vehicle's architecture, time always
        channels = [c for c in channels if c.name in members]
        if "time_s" not in members:
            raise ResultFileError(f"{p}: result file lacks channels time_s")
        samples = _manifest_length(manifest, "samples", p)
        cyc = manifest["cycle"]
        if not isinstance(cyc, dict):
            raise ResultFileError(f"{p}: damaged result file, 'cycle' is not a table")
        points = _manifest_length(cyc, "points", p)
        if samples is None:  # an older file: every channel as long as the first, unread
            sizes = {members[c.name]: _member_size(zf, members[c.name], p) for c in channels}
            if len(set(sizes.values())) != 1:
                raise ResultFileError(f"{p}: channels differ in size: {sizes}")
            samples = (next(iter(sizes.values())) - 128) // 8 if sizes else None
        data = {c.name: _read_array(zf, members[c.name], p, samples) for c in channels}
        lengths = {name: a.size for name, a in data.items()}
        if len(set(lengths.values())) != 1:
            raise ResultFileError(f"{p}: channels differ in length: {lengths}")
        time_s = _read_array(zf, "cycle/time_s.npy", p, points)
        speed = _read_array(zf, "cycle/speed_m_s.npy", p, points)
        grade = _read_array(zf, "cycle/grade_rad.npy", p, points) if cyc.get("has_grade") else None
        ambient = _read_cycle_ambient(zf, cyc, p)
    cycle_arrays = [("cycle/time_s.npy", time_s), ("cycle/speed_m_s.npy", speed)]
    if grade is not None:
        cycle_arrays.append(("cycle/grade_rad.npy", grade))
    cycle_arrays += [(f"cycle/{name}.npy", arr) for name, arr in ambient.items()]
    try:
        cycle = DriveCycle(
            time_s=time_s,
            speed_m_s=speed,
            grade_rad=grade,
            name=str(cyc.get("name", "custom")),
            source=str(cyc.get("source", "")),
            **ambient,
        )
    except ValueError as exc:
        raise ResultFileError(f"{p}: the stored drive cycle is not valid: {exc}") from exc
    try:
        vehicle = VehicleConfig.model_validate(manifest["vehicle"])
    except ValueError as exc:
        raise ResultFileError(f"{p}: the stored vehicle does not validate: {_brief(exc)}") from exc
    try:
        config = SimulationConfig.model_validate(manifest["config"])
    except ValueError as exc:
        raise ResultFileError(
            f"{p}: the stored configuration does not validate: {_brief(exc)}"
        ) from exc
    warnings = manifest.get("warnings", [])
    summary = _decode_numbers(manifest["summary"], "summary", p)
    audit = _decode_numbers(manifest["audit"], "audit", p)
    status = _decode_numbers(manifest["status"], "status", p)
    _check_summary(manifest, data, cycle_arrays, p)
    return dict(
        data=data,
        summary=summary,
        audit=audit,
        status=status,
        vehicle=vehicle,
        cycle=cycle,
        config=config,
        warnings=[str(w) for w in warnings] if isinstance(warnings, list) else [],
        meta={
            "hevsim_version": str(manifest.get("hevsim_version", "")),
            "created_utc": str(manifest.get("created_utc", "")),
            "format_version": manifest["format_version"],
            "file": str(p),
        },
    )


def _read_cycle_ambient(zf: zipfile.ZipFile, cyc: dict, path: Path) -> dict[str, np.ndarray]:
    """The cycle's ambient arrays (none in a file written before they were stored)."""
    names = cyc.get("ambient", [])
    if not isinstance(names, list) or not set(names) <= set(_AMBIENT_FIELDS):
        raise ResultFileError(f"{path}: damaged result file, bad cycle ambient {names!r}")
    if not names:
        return {}
    points = _manifest_length(cyc, "ambient_points", path)
    return {name: _read_array(zf, f"cycle/{name}.npy", path, points) for name in names}


def _member_size(zf: zipfile.ZipFile, name: str, path: Path) -> int:
    try:
        return zf.getinfo(name).file_size
    except KeyError:
        raise ResultFileError(f"{path}: damaged result file, member {name!r} is missing") from None


def _brief(exc: Exception) -> str:
    """A pydantic error on one line: ``key.path: message; ...``."""
    errors = getattr(exc, "errors", None)
    if not callable(errors):
        return str(exc)
    return "; ".join(
        f"{'.'.join(str(x) for x in e.get('loc', ()))}: {e.get('msg', '')}" for e in errors()
    )


_TRUNCATED = "a ZIP archive without its central directory at the end"


def _foreign_hint(path: Path) -> str:
    """What a non-ZIP file looks like, for the error message."""
    try:
        with path.open("rb") as fh:
            head = fh.read(8)
    except OSError:
        return ""
    if head.startswith(b"PAR1"):
        return "it is a Parquet time-series export, not a .hevsim result"
    if head.startswith(b"MDF     "):
        return "it is an MDF file (a time-series export), not a .hevsim result"
    if head.startswith(b"PK"):
        return _TRUNCATED
    if head.startswith(b"#") or head[:1].isalpha():
        return "it looks like text (a CSV export?), not a .hevsim result"
    return ""
