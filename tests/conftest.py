"""Shared fixtures of the simulation tests: small cycles built in code and cached baseline runs.

The first simulation in a fresh process compiles the kernel (~10-15 s, then cached on disk);
session-scoped fixtures make every later test reuse both the compiled code and the runs.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import hevsim
from hevsim import DriveCycle, Result, SimulationConfig
from hevsim.units import M_S_PER_KM_H

#: the four cycles of the paper's Table 7
PAPER_CYCLES = ("nedc", "ftp75", "hwfet", "jp1015")

#: breakpoints of the ~60-s test cycle [s], [km/h]: idle, ramp to 50 km/h, cruise, brake, idle
SHORT_CYCLE_TIME_S = (0.0, 5.0, 20.0, 35.0, 50.0, 60.0)
SHORT_CYCLE_SPEED_KM_H = (0.0, 0.0, 50.0, 50.0, 0.0, 0.0)

#: source folder of the package under test, for subprocesses (the package is not installed)
SRC_DIR = Path(hevsim.__file__).resolve().parents[1]

#: at most this many pytest-xdist workers for ``-n auto`` (pyproject's addopts): each holds its
#: own compiled kernels and session runs (about 1 GiB), and a many-core machine would spend
#: more on starting workers and compiling the same kernels in each than the few long tests save
MAX_WORKERS = 4


#: the table cache of this pytest run (set by the controller, inherited by the xdist workers
#: and by every subprocess a test starts), so the suite neither reads a user's cached tables
#: nor leaves its variants' tables in the user's cache; None when ``$HEVSIM_TABLE_CACHE`` was set
_RUN_TABLE_CACHE: Path | None = None


def pytest_configure(config) -> None:
    global _RUN_TABLE_CACHE
    import os
    import tempfile

    if hasattr(config, "workerinput") or "HEVSIM_TABLE_CACHE" in os.environ:
        return
    _RUN_TABLE_CACHE = Path(tempfile.mkdtemp(prefix="hevsim-test-tables-"))
    os.environ["HEVSIM_TABLE_CACHE"] = str(_RUN_TABLE_CACHE)


def pytest_unconfigure(config) -> None:
    import os
    import shutil

    if _RUN_TABLE_CACHE is not None:
        os.environ.pop("HEVSIM_TABLE_CACHE", None)
        shutil.rmtree(_RUN_TABLE_CACHE, ignore_errors=True)


def pytest_xdist_auto_num_workers(config) -> int:
    """``-n auto``: one worker per core, at most :data:`MAX_WORKERS`."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, MAX_WORKERS))


def make_cycle(time_s, speed_km_h, name: str) -> DriveCycle:
    """A flat-road cycle through the breakpoints ``(time [s], speed [km/h])``, linear between."""
    return DriveCycle(
        time_s=np.asarray(time_s, dtype=float),
        speed_m_s=np.asarray(speed_km_h, dtype=float) * M_S_PER_KM_H,
        name=name,
        source="built in code by the tests",
    )


@pytest.fixture(scope="session")
def short_cycle() -> DriveCycle:
    """60 s: 5 s idle, 0-50 km/h in 15 s, 15 s cruise, 50-0 km/h in 15 s, 10 s idle."""
    return make_cycle(SHORT_CYCLE_TIME_S, SHORT_CYCLE_SPEED_KM_H, "short60")


@pytest.fixture(scope="session")
def standstill_cycle() -> DriveCycle:
    """60 s at rest."""
    return make_cycle((0.0, 60.0), (0.0, 0.0), "standstill60")


@pytest.fixture(scope="session")
def baseline_vehicle() -> hevsim.VehicleConfig:
    """The shipped baseline vehicle."""
    return hevsim.load_vehicle("baseline")


RunCache = Callable[..., tuple[Result, list[warnings.WarningMessage]]]


@pytest.fixture(scope="session")
def baseline_run(baseline_vehicle) -> RunCache:
    """``baseline_run(cycle_name, **config)`` -> (Result, warnings raised by the run), cached.

    Warnings are recorded rather than raised, so one cycle's trace miss fails only the test that
    checks tracking, not every test that reuses the run.
    """
    cache: dict[tuple, tuple[Result, list[warnings.WarningMessage]]] = {}

    def run(cycle: str, **config) -> tuple[Result, list[warnings.WarningMessage]]:
        key = (cycle, tuple(sorted(config.items())))
        if key not in cache:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = hevsim.simulate(baseline_vehicle, cycle, SimulationConfig(**config))
            cache[key] = (result, list(caught))
        return cache[key]

    return run


@pytest.fixture(scope="session")
def paper_runs(baseline_run) -> dict[tuple[str, str], Result]:
    """Baseline and HEV on the paper's four cycles (HEV with its SOC-corrected economy)."""
    runs = {("baseline", c): baseline_run(c)[0] for c in PAPER_CYCLES}
    hev = hevsim.load_vehicle("hev")
    for cycle in PAPER_CYCLES:
        runs[("hev", cycle)] = hevsim.simulate(hev, cycle)
    return runs


#: the project's shared reference data, laid beside the checkout (not shipped with the package)
REFERENCE_ROOT = Path(__file__).resolve().parents[1].parent / "shared" / "reference"


def reference_file(*parts: str) -> Path:
    """A file of ../shared/reference; the calling test is skipped when it is not there."""
    path = REFERENCE_ROOT.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference data {path} is not next to this checkout")
    return path


def epa_subset(path: Path, ids) -> Path:
    """The development EPA file's rows of the test vehicles ``ids`` (in the file's order),
    written to ``path``: a tiny test-car file for ``hevsim validate epa``."""
    import csv

    from hevsim.vehicles import epa

    with epa.default_test_cars_path().open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    id_col = rows[0].index("Test Vehicle ID")
    with path.open("w", newline="", encoding="utf-8") as fh:
        csv.writer(fh).writerows([rows[0]] + [r for r in rows[1:] if r[id_col] in ids])
    return path
