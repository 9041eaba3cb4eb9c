"""The compiled kernels' cache survives a moved or copied install (issue "Speed", item 6):
hevsim's kernels are cached by their place in the package, keyed by the content of every
kernel source, not by the folder the package sits in."""

from __future__ import annotations

import inspect
import json
import os
import shutil
import subprocess
import sys

import pytest

import hevsim
from hevsim.core import jit
from hevsim.core.jit import CACHE_DIR, JIT_DISABLED, PACKAGE_CACHE_LOCATOR

pytestmark = pytest.mark.skipif(
    JIT_DISABLED or PACKAGE_CACHE_LOCATOR is None, reason="no compiled kernels to cache"
)

_RUN = r"""
import json, sys
import numpy as np
import hevsim
vehicle = hevsim.load_vehicle("bev")
cycle = hevsim.DriveCycle(time_s=np.array([0.0, 5.0, 15.0, 20.0]),
                          speed_m_s=np.array([0.0, 8.0, 8.0, 0.0]), name="tiny")
result = hevsim.simulate(vehicle, cycle, {"on_trace_miss": "ignore"})
stats = vehicle.architecture.kernels(vehicle).run_kernel.stats
print(json.dumps({"file": hevsim.__file__, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()),
                  "energy": result.summary["battery_energy_kwh"]}))
"""


def test_hevsim_kernels_are_cached_by_their_place_in_the_package(tmp_path):
    from hevsim.components import body_kernels

    func = body_kernels.road_load_force.py_func
    locator = PACKAGE_CACHE_LOCATOR.from_function(func, inspect.getfile(func))
    assert locator.get_cache_path() == str(CACHE_DIR / "hevsim_components")
    elsewhere = tmp_path / "not_hevsim.py"
    elsewhere.write_text("def f():\n    return 1\n")
    assert PACKAGE_CACHE_LOCATOR.from_function(func, str(elsewhere)) is None
    assert jit.PACKAGE_ROOT == jit.Path(hevsim.__file__).resolve().parent


@pytest.mark.slow
def test_a_copied_install_reuses_the_compiled_kernels(tmp_path):
    package = jit.PACKAGE_ROOT
    runs = []
    for name in ("first", "copy"):
        root = tmp_path / name
        shutil.copytree(package, root / "hevsim", ignore=shutil.ignore_patterns("__pycache__"))
        env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
        # an explicit cache folder would hold both copies' kernels apart from NUMBA_CACHE_DIR
        for name in ("NUMBA_DISABLE_JIT", "HEVSIM_KERNEL_CACHE"):
            env.pop(name, None)
        proc = subprocess.run(
            [sys.executable, "-c", _RUN], env=env, capture_output=True, text=True, timeout=600
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    first, copy = runs
    assert first["file"] != copy["file"] and str(tmp_path / "copy") in copy["file"]
    assert first["misses"] >= 1  # compiled into the empty cache
    assert copy["hits"] >= 1 and copy["misses"] == 0  # the copy compiled nothing
    assert copy["energy"] == first["energy"]


SETUP_PY = jit.PACKAGE_ROOT.parents[1] / "setup.py"


@pytest.mark.slow
@pytest.mark.skipif(not SETUP_PY.is_file(), reason="not a source checkout")
def test_the_build_compiles_the_kernels_into_the_package(tmp_path):
    """setup.py's build step (what ``pip install .`` runs) puts the compiled kernels in the
    built package; installed elsewhere with fresh file times and an empty user cache, the
    first run loads them and compiles nothing, and the user's cache stays untouched."""
    build = tmp_path / "build"
    env = dict(os.environ, HEVSIM_PRECOMPILE_VEHICLES="bev")
    for name in ("NUMBA_DISABLE_JIT", "HEVSIM_SKIP_PRECOMPILE", "HEVSIM_KERNEL_CACHE"):
        env.pop(name, None)
    proc = subprocess.run(
        [sys.executable, str(SETUP_PY), "-q", "build_py", "--build-lib", str(build)],
        cwd=SETUP_PY.parent, env=env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "compiling bev" in proc.stdout
    shipped = list((build / "hevsim" / "_kernels").glob("*/hevsim_core/*run_kernel__bev*.nbi"))
    assert shipped, proc.stdout[-2000:]
    # "installed": copied without the build's file times, as an unpacked wheel would be
    site = tmp_path / "site"
    shutil.copytree(build / "hevsim", site / "hevsim", copy_function=shutil.copy)
    user_cache = tmp_path / "user-cache"
    env = dict(os.environ, PYTHONPATH=str(site), NUMBA_CACHE_DIR=str(user_cache))
    for name in ("NUMBA_DISABLE_JIT", "HEVSIM_KERNEL_CACHE"):
        env.pop(name, None)
    proc = subprocess.run(
        [sys.executable, "-c", _RUN], env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = json.loads(proc.stdout.strip().splitlines()[-1])
    assert str(site) in run["file"]
    assert run["hits"] >= 1 and run["misses"] == 0
    assert not (user_cache / "hevsim-numba").exists()


def test_the_install_time_compile_covers_every_built_in_variant():
    from hevsim.architectures import ARCHITECTURES
    from hevsim.precompile import variants

    names = [name for name, _ in variants()]
    assert len(names) == len(set(names))
    assert {"conventional_ivt", "p1_ivt_ecms", "p1_ivt_rule_based", "bev"} <= set(names)
    # every architecture a built-in vehicle uses has at least one variant compiled
    used = {hevsim.load_vehicle(n).architecture_name for n in hevsim.vehicles.vehicle_names()}
    assert used <= set(ARCHITECTURES)
    assert all(any(n.startswith(a) for n in names) for a in used)
