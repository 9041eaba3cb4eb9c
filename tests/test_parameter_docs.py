"""The documentation's generated parameter tables (hevsim.reports.parameter_docs)."""

from __future__ import annotations

import typing

import pytest

from hevsim.components.battery import BatteryParams
from hevsim.components.ivt import IvtParams
from hevsim.reports.parameter_docs import (
    citing_table,
    file_entries,
    parameter_rows,
    parameter_table,
    png_markdown,
    table_class,
    unit_of,
)
from hevsim.vehicles import VehicleConfig

TABLES = [
    name
    for name, f in VehicleConfig.model_fields.items()
    if any(hasattr(a, "model_fields") for a in (f.annotation, *typing.get_args(f.annotation)))
]


def test_unit_from_the_description_before_the_suffix():
    assert unit_of("power_w", "[W] Table 3") == "W"
    # a temperature's _c is degrees Celsius, which only the description can say
    assert unit_of("initial_temperature_c", "start temperature [°C]") == "°C"
    assert unit_of("inertia_kg_m2") == "kg·m²"
    assert unit_of("speed_m_s") == "m/s"
    assert unit_of("ratio_max") == ""


def test_rows_are_the_fields_with_their_bounds_and_defaults():
    rows = {r.name: r for r in parameter_rows(BatteryParams)}
    assert list(rows) == list(BatteryParams.model_fields)
    assert rows["capacity_ah"].default == "6.0"
    assert rows["capacity_ah"].bounds == "(0.0, 500.0]"
    assert rows["soc_min"].bounds == "[0.0, 1.0)"
    assert rows["capacity_ah"].unit == "Ah"
    assert "Table 3" in rows["capacity_ah"].description


@pytest.mark.parametrize("table", TABLES)
def test_every_vehicle_table_has_a_class_and_a_row_per_field(table):
    cls = table_class(table)
    text = parameter_table(table)
    body = text.splitlines()[2:]
    assert len(body) == len(cls.model_fields)
    for line, name in zip(body, cls.model_fields, strict=True):
        assert line.startswith(f"| `{name}` |")
        # every row has the header's number of cells (a | inside a description is escaped)
        assert line.replace("\\|", "").count("|") == 6


def test_an_unknown_table_is_named():
    with pytest.raises(KeyError, match=r"no table \[engin\].*engine"):
        table_class("engin")
    with pytest.raises(KeyError, match="a value, not a table"):
        table_class("name")


def test_file_entries_read_values_and_comments_of_one_table():
    ivt = file_entries("hev", "ivt")
    assert ivt["final_drive_ratio"] == ("5.20", "Table 4")
    assert ivt["ratio_max"][1].startswith("1 / 0.287")
    # the comment continued on the indented lines below its key is joined to it
    body = file_entries("hev", "body")
    assert "2219.96 kg" in body["test_mass_kg"][1]
    assert set(ivt) <= set(IvtParams.model_fields)
    # keys of another table are not taken
    assert "bore_mm" not in ivt


def test_file_entries_of_a_path_and_a_hash_inside_a_string(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text('[body]\ntyre_size = "a#b"  # quoted\n  # more\n[engine]\nbore_mm = 1.0\n')
    assert file_entries(path, "body") == {"tyre_size": ('"a#b"', "quoted more")}


def test_table_with_a_vehicle_gives_its_values():
    text = parameter_table("ivt", "hev")
    line = next(x for x in text.splitlines() if x.startswith("| `final_drive_ratio`"))
    assert line.endswith("| 5.20 | Table 4 |")
    line = next(x for x in text.splitlines() if x.startswith("| `ratio_min`"))
    assert line.endswith("|  |  |")  # the file leaves it at the default


def test_png_markdown_embeds_the_file(tmp_path):
    path = tmp_path / "x.png"
    path.write_bytes(b"\x89PNG\r\n")
    assert png_markdown(path, "fig") == "![fig](data:image/png;base64,iVBORw0K)"


def test_citing_table_finds_every_table_5_key_of_the_hev():
    text = citing_table("hev", "Table 5")
    keys = [line.split("`")[1] for line in text.splitlines()[2:]]
    # the paper's Table 5: six inertias and six time constants (engine and flywheel apart)
    assert len(keys) == 12
    assert "ivt.input_inertia_kg_m2" in keys and "battery.voltage_time_constant_s" in keys
    line = next(x for x in text.splitlines() if "`body.wheel_inertia_kg_m2`" in x)
    assert "| 0.5 |" in line


def test_citing_table_matches_whole_citations_and_refuses_none():
    assert "final_drive_ratio" in citing_table("hev", "Table 4")  # "Table 4." at the end
    with pytest.raises(ValueError, match="no key of 'hev' cites 'Table 50'"):
        citing_table("hev", "Table 50")


def test_sphinx_roles_read_as_code():
    rows = {r.name: r for r in parameter_rows(table_class("body"))}
    assert "(see `hevsim.VehicleConfig.test_mass_kg`)" in rows["test_mass_kg"].description


def test_brackets_in_a_description_are_not_read_as_a_reference_link():
    # "[kg m2] [1]": a unit and a footnote, which Markdown would take for a reference link
    text = parameter_table("torque_converter")
    row = next(line for line in text.splitlines() if line.startswith("| `impeller_inertia"))
    assert "\\[kg m2\\] \\[1\\]" in row
