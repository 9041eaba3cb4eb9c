"""Stepping a run from outside: the compiled loop paused at each supervisory tick.

:class:`SteppedRun` is the one public way to advance a packed run a segment at a time, read
its sensors and hold supervisory requests from outside — used by ``simulate(...,
controller=...)`` (a user's Python controller, through :mod:`hevsim.cosim.step`) and by the
FMI plant (:class:`hevsim.cosim.fmi.PlantStepper`). Everything else — driver, ECU, MCU, BCU,
TCU, plant, events, log — is the same compiled code as the built-in path.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import layout as L
from ..core.interp import lookup1
from ..core.loop import (
    LS_ACC,
    LS_BRK,
    LS_DONE,
    LS_GRADE,
    LS_N_LOGGED,
    LS_V_REF,
    N_LOOP_STATE,
    N_SCRATCH_ROWS,
)
from ..errors import SimulationError
from .pack import PackedRun, RunArrays


class SteppedRun:
    """A packed run advanced segment by segment, pausing at supervisory ticks.

    Parameters
    ----------
    run : PackedRun
    arrays : RunArrays
        the log, status and controller arrays the run fills
    scu_period_steps : int, optional
        pause every this many communication intervals (default: the vehicle's SCU period)
    """

    def __init__(self, run: PackedRun, arrays: RunArrays, scu_period_steps: int | None = None):
        self.run = run
        self.arrays = arrays
        self.periods = run.periods.copy()
        if scu_period_steps is not None:
            self.periods[3] = scu_period_steps
        self.x = run.x0.copy()
        self.ls = np.zeros(N_LOOP_STATE)
        self.scratch = np.zeros((N_SCRATCH_ROWS, L.N_STATES))
        self.step_index = 0
        run.kernels.start_run(self.x, run.p, arrays.status, self.ls)

    @property
    def dt_s(self) -> float:
        """Communication interval [s]."""
        return float(self.run.p[L.P_DT_COMM])

    @property
    def time_s(self) -> float:
        """Time of the current communication point [s]."""
        return self.step_index * self.dt_s

    @property
    def done(self) -> bool:
        """True when the run has ended (its last step, or a non-finite state)."""
        return self.ls[LS_DONE] > 0.5 or self.step_index > self.run.n_steps

    @property
    def n_logged(self) -> int:
        """Log rows written so far."""
        return int(self.ls[LS_N_LOGGED])

    @property
    def pedals(self) -> tuple[float, float]:
        """(accelerator, brake) of the driver at the pause [-]."""
        return float(self.ls[LS_ACC]), float(self.ls[LS_BRK])

    @property
    def grade_rad(self) -> float:
        """Road grade at the pause [rad]."""
        return float(self.ls[LS_GRADE])

    @property
    def reference_speed_m_s(self) -> float:
        """The cycle's speed at the pause [m/s]."""
        return float(self.ls[LS_V_REF])

    def advance(self, pause_every: int | None = None) -> int:
        """Run to the next supervisory tick (or every ``pause_every`` intervals); returns the
        step where it paused. Raises :class:`SimulationError` on a non-finite state."""
        if pause_every is not None:
            self.periods[3] = max(int(pause_every), 1)
        run, a = self.run, self.arrays
        self.step_index = run.kernels.run_segment(
            self.x,
            run.p,
            run.tab,
            self.step_index,
            run.n_steps,
            self.periods,
            run.log_every,
            run.atol,
            a.log,
            a.status,
            a.cs,
            a.r,
            a.u,
            self.ls,
            self.scratch,
            True,
        )
        if a.status[L.S_NAN] > 0:
            raise SimulationError(
                f"the plant state became non-finite at t = {a.status[L.S_NAN_T]:.3f} s"
            )
        return self.step_index

    @property
    def control(self):
        """The architecture's :class:`~hevsim.architectures.base.ControlInterface`."""
        return self.run.architecture.control

    def sensor_values(self) -> dict[str, float]:
        """What a supervisory controller reads now (SI units, names of
        :class:`hevsim.cosim.Sensors`): the common sensors and the architecture's own."""
        run, x, p = self.run, self.x, self.run.p
        acc, brk = self.pedals
        v = float(x[L.X_VEHICLE_SPEED])
        tables = run.tables
        if tables is not None:
            t_wheel_max = float(np.interp(v, tables.speed_grid_m_s, tables.max_wheel_torque_n_m))
        else:
            t_wheel_max = float(
                lookup1(run.tab, p, L.T_MAX_WHEEL_TORQUE, p[L.P_V_GRID0], p[L.P_V_INV_DV], v)
            )
        values = {
            "time_s": self.time_s,
            "accelerator_pedal": acc,
            "brake_pedal": brk,
            "vehicle_speed_m_s": v,
            "grade_rad": self.grade_rad,
            "max_wheel_torque_n_m": t_wheel_max,
            "wheel_torque_demand_n_m": acc * t_wheel_max,
            "brake_torque_demand_n_m": brk * float(p[L.P_BRAKE_MAX_TORQUE]),
        }
        values.update(self.control.read(self))
        return values

    def request_limits(self) -> dict[str, tuple[float, float]]:
        """The range each numeric command of the architecture must lie in."""
        return self.control.limits(self.run.p)

    def hold_requests(self, values: dict[str, float], wheel_power_w: float | None = None) -> None:
        """Hold checked requests until the next tick. A controller from outside gives the
        demanded ``wheel_power_w`` [W] for the log; the channels only the built-in strategy
        fills (its mode and engine-speed target) are then marked as not set, and what the
        local controllers read over the bus beside the commands is filled from the sensors."""
        control = self.control
        r = self.arrays.r
        if wheel_power_w is not None:
            r[L.R_WHEEL_POWER] = wheel_power_w
            r[L.R_MODE] = -1.0
            r[L.R_TARGET_SPEED] = math.nan  # unless a command (power-split, series) sets it
        for name, slot in control.commands:
            r[slot] = float(values[name])
        if wheel_power_w is not None and control.bus is not None:
            control.bus(r, self.x, self.run.p, self.run.tab)

    def builtin_requests(self, period_s: float) -> dict[str, float]:
        """The built-in compiled strategy's requests for this tick (its memory lives in the
        run's arrays), as the architecture's command values."""
        run, a = self.run, self.arrays
        acc, brk = self.pedals
        run.kernels.supervisor_step(
            a.r, a.cs, self.x, acc, brk, run.p, run.tab, self.grade_rad, period_s, a.status
        )
        return {name: float(a.r[slot]) for name, slot in self.control.commands}

    def outputs(self) -> dict[str, float]:
        """Totals a master may read beside the sensors."""
        return {
            "fuel_mass_kg": float(self.x[L.X_FUEL_MASS]),
            "distance_m": float(self.x[L.X_DISTANCE]),
            "reference_speed_m_s": self.reference_speed_m_s,
        }


def check_steppable(run: PackedRun, who: str) -> None:
    """Refuse an architecture that declares no commands for a controller from outside."""
    if run.architecture.control is None:
        raise SimulationError(
            f"{who}: architecture {run.architecture.name!r} declares no commands for a "
            "controller of one's own (Architecture.control); use its built-in controllers"
        )
