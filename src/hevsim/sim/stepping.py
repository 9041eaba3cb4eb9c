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

#: the supervisory requests a controller from outside may hold, in ``layout.R_*`` order
REQUEST_SLOTS = {
    "engine_torque_n_m": L.R_ENGINE_TORQUE,
    "ratio": L.R_RATIO,
    "brake_torque_n_m": L.R_BRAKE_TORQUE,
    "isa_torque_n_m": L.R_ISA_TORQUE,
    "clutch": L.R_CLUTCH,
    "fuel_on": L.R_FUEL_ON,
    "engine_on": L.R_ENGINE_ON,
}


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

    def sensor_values(self) -> dict[str, float]:
        """What a supervisory controller reads now (SI units, names of
        :class:`hevsim.cosim.Sensors`)."""
        run, x, p = self.run, self.x, self.run.p
        acc, brk = self.pedals
        v = float(x[L.X_VEHICLE_SPEED])
        w = float(x[L.X_INPUT_SPEED])
        tables = run.tables
        t_wheel_max = float(np.interp(v, tables.speed_grid_m_s, tables.max_wheel_torque_n_m))
        engine = run.engine_map
        battery = run.battery_tables
        if battery is not None:
            soc = float(x[L.X_SOC])
            voltage = float(np.interp(soc, battery.soc_grid, battery.ocv_v)) - float(
                x[L.X_POLARISATION]
            )
            from ..components.battery_kernels import battery_power_limits
            from ..components.isa_kernels import isa_limits

            p_dis, p_chg = battery_power_limits(p, run.tab, soc)
            t_min, t_max = isa_limits(p, run.tab, max(w, 0.0), p_dis, p_chg)
            t_isa = float(x[L.X_ISA_TORQUE])
        else:
            soc = voltage = math.nan
            t_min = t_max = t_isa = 0.0
        return {
            "time_s": self.time_s,
            "accelerator_pedal": acc,
            "brake_pedal": brk,
            "vehicle_speed_m_s": v,
            "engine_speed_rad_s": w,
            "ratio": float(x[L.X_RATIO]),
            "clutch_engagement": float(x[L.X_CLUTCH]),
            "grade_rad": self.grade_rad,
            "max_wheel_torque_n_m": t_wheel_max,
            "wheel_torque_demand_n_m": acc * t_wheel_max,
            "brake_torque_demand_n_m": brk * float(p[L.P_BRAKE_MAX_TORQUE]),
            "engine_full_load_n_m": float(
                np.interp(max(w, 0.0), engine.speed_grid_rad_s, engine.full_load_torque_n_m)
            ),
            "soc": soc,
            "battery_voltage_v": voltage,
            "isa_torque_n_m": t_isa,
            "isa_torque_min_n_m": float(t_min),
            "isa_torque_max_n_m": float(t_max),
        }

    def request_limits(self) -> dict[str, tuple[float, float]]:
        """The range each numeric request must lie in."""
        p = self.run.p
        isa = float(p[L.P_ISA_MAX_TORQUE]) if self.run.architecture.has_battery else 0.0
        return {
            "engine_torque_n_m": (-1000.0, 2000.0),
            "ratio": (float(p[L.P_RATIO_MIN]), float(p[L.P_RATIO_MAX])),
            "brake_torque_n_m": (0.0, float(p[L.P_BRAKE_MAX_TORQUE])),
            "isa_torque_n_m": (-isa, isa),
            "clutch": (0.0, 1.0),
        }

    def hold_requests(self, values: dict[str, float], wheel_power_w: float | None = None) -> None:
        """Hold checked requests until the next tick. A controller from outside gives the
        demanded ``wheel_power_w`` [W] for the log; the channels only the built-in strategy
        fills (its mode and engine-speed target) are then marked as not set."""
        r = self.arrays.r
        for name, slot in REQUEST_SLOTS.items():
            r[slot] = float(values[name])
        if wheel_power_w is not None:
            r[L.R_WHEEL_POWER] = wheel_power_w
            r[L.R_MODE] = -1.0
            r[L.R_TARGET_SPEED] = math.nan

    def builtin_requests(self, period_s: float) -> dict[str, float]:
        """The built-in compiled strategy's requests for this tick (its memory lives in the
        run's arrays), as request values."""
        run, a = self.run, self.arrays
        acc, brk = self.pedals
        run.kernels.supervisor_step(
            a.r, a.cs, self.x, acc, brk, run.p, run.tab, self.grade_rad, period_s, a.status
        )
        return {name: float(a.r[slot]) for name, slot in REQUEST_SLOTS.items()}

    def outputs(self) -> dict[str, float]:
        """Totals a master may read beside the sensors."""
        return {
            "fuel_mass_kg": float(self.x[L.X_FUEL_MASS]),
            "distance_m": float(self.x[L.X_DISTANCE]),
            "reference_speed_m_s": self.reference_speed_m_s,
        }


def check_steppable(run: PackedRun, who: str) -> None:
    """Refuse an architecture whose commands the step interface does not describe yet."""
    if not run.architecture.has_engine:
        raise SimulationError(
            f"{who}: the step interface drives engine, IVT and ISA commands; architecture "
            f"{run.architecture.name!r} has no engine (use its built-in controllers)"
        )
    if run.architecture.step_interface_refused:
        raise SimulationError(
            f"{who}: architecture {run.architecture.name!r} cannot be driven through the step "
            f"interface yet: {run.architecture.step_interface_refused} (use its built-in "
            "controllers)"
        )
