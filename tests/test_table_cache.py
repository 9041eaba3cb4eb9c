"""The on-disk cache of built strategy tables (issue "Speed", item 7): a new process loads the
tables another built, bit for bit, and a damaged or unwritable cache never stops a run."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import hevsim
from hevsim.architectures import ivt_driveline, p1_ivt
from hevsim.core import table_cache
from hevsim.sim.pack import pack


@pytest.fixture
def cache_in(tmp_path, monkeypatch):
    """The table cache in a fresh folder, the in-process caches emptied around the test."""
    monkeypatch.setenv("HEVSIM_TABLE_CACHE", str(tmp_path / "tables"))
    for builder in (p1_ivt.ecms_tables, ivt_driveline.supervisor_tables):
        builder.cache_clear()
    yield tmp_path / "tables"
    for builder in (p1_ivt.ecms_tables, ivt_driveline.supervisor_tables):
        builder.cache_clear()


def _hev_tables():
    vehicle = hevsim.load_vehicle("hev")
    packed = pack(vehicle, hevsim.load_cycle("jp1015"), hevsim.SimulationConfig())
    return vehicle, packed


def _ecms_args(vehicle):
    return p1_ivt.ecms_table_args(vehicle)


def _files(folder):
    return sorted(p.relative_to(folder).parts[1] for p in folder.rglob("*.pickle"))


def _assert_same_tables(a, b):
    assert type(a) is type(b)
    for name, value in vars(a).items():
        other = getattr(b, name)
        if isinstance(value, np.ndarray):
            assert value.dtype == other.dtype, name
            assert np.array_equal(value, other, equal_nan=True), name
        else:
            assert value == other, name


def test_a_new_process_loads_the_tables_instead_of_building_them(cache_in, monkeypatch):
    _hev_tables()
    assert _files(cache_in) == ["p1_ecms_tables", "supervisor_tables"]
    for builder in (p1_ivt.ecms_tables, ivt_driveline.supervisor_tables):
        builder.cache_clear()  # as in a new process: only the disk holds them now

    def must_not_build(*args, **kwargs):
        raise AssertionError("built again although the cache holds it")

    monkeypatch.setattr(p1_ivt, "build_ecms_tables", must_not_build)
    monkeypatch.setattr(ivt_driveline, "build_supervisor_tables", must_not_build)
    vehicle, _ = _hev_tables()
    loaded = p1_ivt.ecms_tables(*_ecms_args(vehicle))
    monkeypatch.undo()
    built = p1_ivt.ecms_tables.__wrapped__.uncached(*_ecms_args(vehicle))
    _assert_same_tables(loaded, built)
    arrays = [v for v in vars(loaded).values() if isinstance(v, np.ndarray)]
    assert arrays and not any(a.flags.writeable for a in arrays)  # read-only, as built


def test_a_run_is_the_same_with_its_tables_from_disk(cache_in, monkeypatch):
    def run():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return hevsim.simulate("hev", "jp1015", {"soc_correction": "none"}).summary

    monkeypatch.setenv("HEVSIM_TABLE_CACHE", "off")
    built = run()
    assert not cache_in.exists()  # "off" writes nothing
    monkeypatch.setenv("HEVSIM_TABLE_CACHE", str(cache_in))
    for builder in (p1_ivt.ecms_tables, ivt_driveline.supervisor_tables):
        builder.cache_clear()
    run()  # writes them
    for builder in (p1_ivt.ecms_tables, ivt_driveline.supervisor_tables):
        builder.cache_clear()
    loaded = run()  # reads them
    timing = {"real_time_factor", "kernels_wall_time_s", "wall_time_s"}
    figures = sorted(set(built) - timing)
    assert len(figures) > 20
    assert {k: loaded[k] for k in figures} == {k: built[k] for k in figures}


def test_a_damaged_file_is_built_again_and_rewritten(cache_in):
    vehicle, _ = _hev_tables()
    (path,) = cache_in.rglob("*.pickle") and list((cache_in).rglob("p1_ecms_tables/*.pickle"))
    path.write_bytes(b"not a pickle")
    p1_ivt.ecms_tables.cache_clear()
    tables = p1_ivt.ecms_tables(*_ecms_args(vehicle))
    _assert_same_tables(tables, p1_ivt.ecms_tables.__wrapped__.uncached(*_ecms_args(vehicle)))
    assert path.read_bytes()[:1] == b"\x80"  # a pickle again
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")]  # no leftovers


def test_an_unwritable_cache_still_builds(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("the cache folder cannot be made under a file")
    monkeypatch.setenv("HEVSIM_TABLE_CACHE", str(blocker))
    p1_ivt.ecms_tables.cache_clear()
    try:
        vehicle = hevsim.load_vehicle("hev")
        tables = p1_ivt.ecms_tables(*_ecms_args(vehicle))
    finally:
        p1_ivt.ecms_tables.cache_clear()
    _assert_same_tables(tables, p1_ivt.ecms_tables.__wrapped__.uncached(*_ecms_args(vehicle)))


def test_the_key_is_the_arguments_content():
    hev = hevsim.load_vehicle("hev")
    same = hevsim.load_vehicle("hev")
    bigger = hev.with_updates({"isa.max_power_motoring_w": 20000.0})
    key = table_cache.content_key("t", _ecms_args(hev), {})
    assert key == table_cache.content_key("t", _ecms_args(same), {})
    assert key != table_cache.content_key("t", _ecms_args(bigger), {})
    assert key != table_cache.content_key("other", _ecms_args(hev), {})
    code = (
        "import hevsim\nfrom hevsim.core import table_cache\n"
        "from tests.test_table_cache import _ecms_args\n"
        "print(table_cache.content_key('t', _ecms_args(hevsim.load_vehicle('hev')), {}))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}  # another process, another str hashing
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True,
        cwd=os.path.dirname(os.path.dirname(__file__)),
    )  # fmt: skip
    assert out.stdout.strip() == key


def test_values_without_a_stable_content_are_built_not_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HEVSIM_TABLE_CACHE", str(tmp_path))
    calls = []

    @table_cache.disk_cached("probe")
    def build(x):
        calls.append(x)
        return np.arange(3.0)

    build(object())
    build(object())
    assert len(calls) == 2 and not list(tmp_path.rglob("*.pickle"))
    build(1.5)
    build(1.5)
    assert len(calls) == 3 and len(list(tmp_path.rglob("*.pickle"))) == 1


def test_an_edited_data_file_moves_the_cache_folder(tmp_path, monkeypatch):
    data = tmp_path / "data"
    data.mkdir()
    for path in sorted(table_cache.DATA_DIR.glob("*.csv")):
        (data / path.name).write_bytes(path.read_bytes())
    monkeypatch.setattr(table_cache, "DATA_DIR", data)
    copied = table_cache._sources_hash.__wrapped__()
    assert copied == table_cache._sources_hash()  # the same content, the same folder
    isa_map = data / "mc_insight_draft_eff_map.csv"
    isa_map.write_bytes(isa_map.read_bytes() + b"\n")
    assert table_cache._sources_hash.__wrapped__() != copied
