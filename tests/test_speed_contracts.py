"""The hot path stays free of numba's reference counting (issue "Speed", item 1).

Every compiled kernel of the core, the components, the controllers and the architectures is
compiled with ``_nrt=False`` — an atomic increment and decrement per array argument per call
was 76 % of a warm run — except the entry points that allocate once per run (marked
``allocates=True``), which keep it. A kernel that slips back to reference counting fails here.
"""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import hevsim
from hevsim.architectures import ARCHITECTURES
from hevsim.core import layout as L
from hevsim.core.jit import JIT_DISABLED
from hevsim.sim.config import SimulationConfig
from hevsim.sim.pack import new_run_arrays, pack, run_compiled

pytestmark = pytest.mark.skipif(JIT_DISABLED, reason="kernels are plain Python")

#: a built-in vehicle of each architecture
ONE_PER_ARCHITECTURE = ("baseline", "hev", "bev", "cx5_at", "prius", "explorer_hev", "note_epower")

#: entry points that allocate their arrays (once per run) and so keep reference counting
ALLOCATING = {"run_kernel"}

KERNEL_PACKAGES = ("core", "components", "controllers", "architectures")


def _module_dispatchers():
    for package in KERNEL_PACKAGES:
        pkg = importlib.import_module(f"hevsim.{package}")
        for info in pkgutil.iter_modules(pkg.__path__):
            module = importlib.import_module(f"hevsim.{package}.{info.name}")
            for name, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == module.__name__:
                    yield f"{module.__name__}.{name}", obj


def test_every_module_kernel_is_compiled_without_reference_counting():
    found = dict(_module_dispatchers())
    assert len(found) > 40  # the walk saw the kernels
    with_nrt = [name for name, d in found.items() if d.targetoptions.get("_nrt", True)]
    assert not with_nrt, f"compiled with reference counting: {with_nrt}"


@pytest.mark.parametrize("vehicle_name", ONE_PER_ARCHITECTURE)
def test_the_specialised_loop_counts_references_only_where_it_allocates(vehicle_name):
    vehicle = hevsim.load_vehicle(vehicle_name)
    kernels = vehicle.architecture.kernels(vehicle)
    for name, d in vars(kernels).items():
        assert isinstance(d, CPUDispatcher), name
        nrt = d.targetoptions.get("_nrt", True)
        base = name.split("__")[0]
        assert nrt is (base in ALLOCATING), f"{vehicle_name}: {name} has _nrt={nrt}"


@pytest.mark.parametrize("vehicle_name", ONE_PER_ARCHITECTURE)
def test_no_state_changes_above_what_the_architecture_integrates(vehicle_name):
    """States at and above ``Architecture.n_states`` are not integrated (they belong to other
    architectures): the plant must give them no derivative and start them at zero."""
    vehicle = hevsim.load_vehicle(vehicle_name)
    n_states = vehicle.architecture.n_states
    for _, index, _ in vehicle.architecture.audit_terms:
        assert index < n_states, f"{vehicle_name}: audit state {index} is not integrated"
    run = pack(vehicle, hevsim.load_cycle("FTP-75"), SimulationConfig())
    arrays = new_run_arrays(run)
    x, _ = run_compiled(run, arrays)  # a state and held inputs from the end of a whole cycle
    assert not run.x0[n_states:].any()
    for state in (run.x0, x):
        dx = np.zeros(L.N_STATES)
        run.kernels.plant_derivatives(state, arrays.u, run.p, run.tab, dx, np.zeros(L.N_STATES))
        assert dx[:n_states].any()
        assert not dx[n_states:].any(), f"{vehicle_name}: derivative above n_states={n_states}"


def test_every_architecture_is_checked():
    assert {v.architecture_name for v in map(hevsim.load_vehicle, ONE_PER_ARCHITECTURE)} == (
        set(ARCHITECTURES)
    )


@pytest.mark.parametrize("vehicle_name", ["baseline", "hev"])
@pytest.mark.parametrize("throttle, fuel_on", [(0.45, 1.0), (0.9, 1.0), (0.0, 0.0)])
def test_the_locked_ivt_solve_does_not_depend_on_where_it_starts(vehicle_name, throttle, fuel_on):
    """The locked clutch's torque solve starts in the last evaluation's map cell
    (``aux[A_IVT_LOAD]``) to take one pass instead of several: wherever it starts, the plant's
    derivative and the load it keeps are the same to the last bit (driving and braking)."""
    run = pack(hevsim.load_vehicle(vehicle_name), hevsim.load_cycle("FTP-75"), SimulationConfig())
    arrays = new_run_arrays(run)
    x = run.x0.copy()
    u = arrays.u.copy()
    k = run.p[L.P_FINAL_DRIVE_RATIO] * run.p[L.P_INV_WHEEL_RADIUS]
    x[L.X_INPUT_SPEED] = 180.0
    x[L.X_VEHICLE_SPEED] = 14.0
    x[L.X_RATIO] = k * x[L.X_VEHICLE_SPEED] / x[L.X_INPUT_SPEED]
    x[L.X_THROTTLE] = throttle
    x[L.X_CLUTCH] = 1.0
    u[L.U_CLUTCH_LOCKED] = 1.0
    u[L.U_CLUTCH] = 1.0
    u[L.U_RATIO] = x[L.X_RATIO]
    u[L.U_FUEL_ON] = fuel_on
    results = []
    for load_start in (0.0, 0.05, 0.3, 0.7, 1.0, 3.0):
        dx = np.zeros(L.N_STATES)
        aux = np.zeros(L.N_STATES)
        aux[L.A_IVT_LOAD] = load_start
        run.kernels.plant_derivatives(x, u, run.p, run.tab, dx, aux)
        results.append(
            (dx.tobytes(), aux[L.A_IVT_LOAD], aux[L.A_CLUTCH_TORQUE], aux[L.A_OUTPUT_MAX_TORQUE])
        )
    assert all(r[:2] == results[0][:2] for r in results), [r[1:] for r in results]
    _, load, t_c, t_out_max = results[0]
    assert abs(t_c) > 1.0  # the clutch passes a torque: the solve did work
    assert load == pytest.approx(abs(t_c) / t_out_max, rel=1e-12)
