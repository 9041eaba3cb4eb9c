"""Parameter tables and embedded figures for the documentation, generated from the code.

The model pages of the documentation (``docs/models/``) print their parameter tables with
:func:`parameter_table` when the site builds, so a table is always the code's own: each field of
a vehicle-file table (``[engine]``, ``[isa]`` ...) with its unit, default, allowed range and
description (which names its source), and beside it the value a packaged vehicle file gives with
that line's comment (its source or calibration reason, as the file records it).

The unit is the bracketed unit of the field's description (``"[W] Table 3"``), else the one its
name's suffix spells (:mod:`hevsim.units`), else blank.
"""

from __future__ import annotations

import base64
import math
import os
import re
import typing
from dataclasses import dataclass
from pathlib import Path

from pydantic.fields import FieldInfo

from ..vehicles import VehicleConfig
from ..vehicles.model import table_span, vehicle_text

__all__ = [
    "ParameterRow",
    "citing_table",
    "file_entries",
    "parameter_rows",
    "parameter_table",
    "png_markdown",
    "table_class",
    "unit_of",
]

#: unit spelled by a name's suffix, longest suffix first (hevsim.units lists the SI ones)
_SUFFIX_UNITS = (
    ("_kg_m2", "kg·m²"),
    ("_m_s2", "m/s²"),
    ("_rad_s", "rad/s"),
    ("_g_kwh", "g/kWh"),
    ("_kg_s", "kg/s"),
    ("_km_h", "km/h"),
    ("_n_m", "N·m"),
    ("_m_s", "m/s"),
    ("_m2", "m²"),
    ("_rpm", "rpm"),
    ("_bar", "bar"),
    ("_kwh", "kWh"),
    ("_ohm", "Ω"),
    ("_ah", "Ah"),
    ("_kg", "kg"),
    ("_pa", "Pa"),
    ("_rad", "rad"),
    ("_mm", "mm"),
    ("_kw", "kW"),
    ("_w", "W"),
    ("_j", "J"),
    ("_n", "N"),
    ("_v", "V"),
    ("_a", "A"),
    ("_s", "s"),
    ("_m", "m"),
)

_BRACKET = re.compile(r"\[([^\[\]]{1,20})\]")
_ROLE = re.compile(r":(?:attr|func|class|meth|mod|data):`")


@dataclass(frozen=True)
class ParameterRow:
    """One field of a parameter class, as a documentation table shows it."""

    name: str
    type: str
    unit: str
    default: str
    bounds: str
    description: str


def unit_of(name: str, description: str = "") -> str:
    """The unit of field ``name``: its description's first ``[unit]``, else its suffix's.

    Examples
    --------
    >>> unit_of("power_w", "[W] Table 3"), unit_of("ratio_max"), unit_of("bore_mm")
    ('W', '', 'mm')
    """
    m = _BRACKET.search(description)
    if m:
        return m.group(1).strip()
    for suffix, unit in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def _type_name(annotation) -> str:
    if typing.get_origin(annotation) is typing.Literal:
        return " | ".join(repr(a) for a in typing.get_args(annotation))
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if args and len(args) < len(typing.get_args(annotation)):
        return f"{_type_name(args[0])} or None"
    if typing.get_origin(annotation) is tuple:
        return "tuple"
    return getattr(annotation, "__name__", str(annotation))


def _number(x) -> str:
    if isinstance(x, float):
        if math.isfinite(x) and x == int(x) and abs(x) < 1e6:
            return f"{x:.1f}"
        return f"{x:.6g}"
    return str(x)


def _bounds(field: FieldInfo) -> str:
    if typing.get_origin(field.annotation) is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(field.annotation))
    low = high = ""
    # pydantic keeps Field(ge=..) as annotated-types constraints, each with its one attribute
    for m in field.metadata:
        if getattr(m, "ge", None) is not None:
            low = f"[{_number(m.ge)}"
        elif getattr(m, "gt", None) is not None:
            low = f"({_number(m.gt)}"
        elif getattr(m, "le", None) is not None:
            high = f"{_number(m.le)}]"
        elif getattr(m, "lt", None) is not None:
            high = f"{_number(m.lt)})"
    if not low and not high:
        return ""
    return f"{low or '(−∞'}, {high or '∞)'}"


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    value = field.get_default(call_default_factory=True)
    if isinstance(value, tuple) and len(value) > 6:
        return f"{len(value)} values"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_number(v) for v in value) + ")"
    return _number(value)


def parameter_rows(cls) -> list[ParameterRow]:
    """The fields of a :class:`hevsim.params.Params` subclass, in declaration order."""
    rows = []
    for name, field in cls.model_fields.items():
        # a Sphinx role (":attr:`x`") reads as plain code in Markdown
        description = _ROLE.sub("`", " ".join((field.description or "").split()))
        rows.append(
            ParameterRow(
                name=name,
                type=_type_name(field.annotation),
                unit=unit_of(name, description),
                default=_default(field),
                bounds=_bounds(field),
                description=description,
            )
        )
    return rows


def table_class(table: str):
    """The parameter class of vehicle-file table ``table`` (``"engine"`` -> EngineParams).

    Raises
    ------
    KeyError
        If :class:`hevsim.vehicles.VehicleConfig` has no such table.
    """
    field = VehicleConfig.model_fields.get(table)
    if field is None:
        raise KeyError(f"a vehicle file has no table [{table}]; known: {_tables()}")
    for candidate in (field.annotation, *typing.get_args(field.annotation)):
        if isinstance(candidate, type) and hasattr(candidate, "model_fields"):
            return candidate
    raise KeyError(f"[{table}] is a value, not a table; known tables: {_tables()}")


def _tables() -> str:
    return ", ".join(
        name
        for name, f in VehicleConfig.model_fields.items()
        if any(hasattr(a, "model_fields") for a in (f.annotation, *typing.get_args(f.annotation)))
    )


_KEY_LINE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")


def _split_comment(rest: str) -> tuple[str, str]:
    """A TOML value and its trailing comment (a ``#`` outside a string starts the comment)."""
    quote = None
    for i, ch in enumerate(rest):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return rest[:i].strip(), rest[i + 1 :].strip()
    return rest.strip(), ""


def file_entries(vehicle: str | os.PathLike, table: str) -> dict[str, tuple[str, str]]:
    """The keys a vehicle file gives in ``[table]``: key -> (value as written, its comment).

    ``vehicle`` is a packaged vehicle's name (``"hev"``) or a TOML path. A comment continued on
    the indented comment lines below its key is joined to it. Comment lines at the start of a
    line (about the table, not one key) are left out.
    """
    lines = vehicle_text(vehicle)[1].splitlines()
    start, end = table_span(lines, table)
    out: dict[str, tuple[str, str]] = {}
    if start is None:
        return out
    last: str | None = None
    for raw in lines[start:end]:
        line = raw.strip()
        if line.startswith("#"):
            if last is not None and raw[:1].isspace():  # an indented continuation
                value, comment = out[last]
                out[last] = (value, f"{comment} {line.lstrip('#').strip()}".strip())
            else:
                last = None
            continue
        m = _KEY_LINE.match(line)
        if m:
            last = m.group(1)
            out[last] = _split_comment(m.group(2))
        elif line:
            last = None
    return out


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*")


def _prose_cell(text: str) -> str:
    """A description or comment: its brackets escaped too, so that ``[kg m2] [1]`` (a unit
    and a footnote) is not read as a Markdown reference link."""
    return _cell(text).replace("[", "\\[").replace("]", "\\]")


def parameter_table(table: str, vehicle: str | None = None) -> str:
    """A Markdown table of vehicle-file table ``table``'s keys, generated from its class.

    Parameters
    ----------
    table : str
        A table of a vehicle file (``"engine"``, ``"isa"``, ``"battery"`` ...).
    vehicle : str, optional
        A packaged vehicle (``"hev"``): two more columns give the value its file sets for each
        key (blank: the default) and that line's comment (its source or reason).

    Returns
    -------
    str
        Markdown: key, unit, default, allowed range, description (and the file's value and
        comment), one row per field in declaration order.
    """
    rows = parameter_rows(table_class(table))
    header = ["key", "unit", "default", "range", "description"]
    entries: dict[str, tuple[str, str]] = {}
    if vehicle is not None:
        header += [f"`{vehicle}.toml`", "its comment"]
        entries = file_entries(vehicle, table)
        unknown = set(entries) - {r.name for r in rows}
        if unknown:
            raise KeyError(f"{vehicle}.toml [{table}] has keys its class lacks: {sorted(unknown)}")
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for r in rows:
        cells = [_cell(c) for c in (f"`{r.name}`", r.unit, r.default, r.bounds)]
        cells.append(_prose_cell(r.description))
        if vehicle is not None:
            value, comment = entries.get(r.name, ("", ""))
            cells += [_cell(value), _prose_cell(comment)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def citing_table(vehicle: str, citation: str) -> str:
    """A Markdown table of every key of ``vehicle`` whose description cites ``citation``.

    Parameters
    ----------
    vehicle : str
        A packaged vehicle (``"hev"``) or a TOML path.
    citation : str
        What the descriptions cite, e.g. ``"Table 5"`` (matched as a whole: ``"Table 5"`` does
        not match ``"Table 50"``).

    Returns
    -------
    str
        Markdown: key path, unit, the vehicle's value (as loaded, defaults included) and the
        description, in the vehicle's table order.

    Raises
    ------
    ValueError
        If no key of the vehicle cites ``citation`` (a misspelt citation is not an empty table).
    """
    from ..vehicles import load_vehicle

    loaded = load_vehicle(vehicle)
    pattern = re.compile(rf"(?<![\w.]){re.escape(citation)}(?!\w|\.\d)")
    lines = ["| key | unit | value | description |", "| --- | --- | --- | --- |"]
    for table in VehicleConfig.model_fields:
        params = getattr(loaded, table)
        if not hasattr(type(params), "model_fields"):
            continue
        for r in parameter_rows(type(params)):
            if pattern.search(r.description):
                value = _number(getattr(params, r.name))
                cells = [_cell(c) for c in (f"`{table}.{r.name}`", r.unit, value)]
                lines.append("| " + " | ".join([*cells, _prose_cell(r.description)]) + " |")
    if len(lines) == 2:
        raise ValueError(f"no key of {vehicle!r} cites {citation!r}")
    return "\n".join(lines)


def png_markdown(path: str | os.PathLike, alt: str) -> str:
    """A Markdown image of the PNG at ``path``, embedded as a data URI (no file to ship)."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"![{alt}](data:image/png;base64,{data})"
