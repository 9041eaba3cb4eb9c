"""How far a run is from the best possible (issue 13, item 2): its fuel beside the
dynamic-programming bound on the same maps, between the same initial and final SOC.

Any :class:`~hevsim.Result` scores the same way, whatever drove it: the built-in compiled
strategy, a user's Python controller through the step interface, or an FMU.

For the conventional baseline the bound is the backward minimum-fuel calculation, so the score
is also the forward model's *forward excess* over what its own maps need (issue 13, item 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers.optimal_kernels import MODE_FUEL_CUT, MODE_FUELLED, MODE_OFF
from ..units import J_PER_KWH
from .dp import (
    PHASE_COAST_BRAKE,
    PHASE_NAMES,
    OptimalResult,
    OptimalSettings,
    optimal,
)

#: the grids of a score: an SOC step of 0.001 changes the bound by < 0.07 % against 0.0005 on
#: the paper's cycles (README), at half the time
SCORE_SETTINGS = OptimalSettings(soc_step=0.001)


def step_integrals(time_s, values, t_u) -> np.ndarray:
    """The integral of a logged signal ``values`` on ``time_s`` [s] over each step of ``t_u``
    (trapezoids on the log, the running integral interpolated at the step ends)."""
    time_s = np.asarray(time_s, dtype=float)
    values = np.asarray(values, dtype=float)
    steps = 0.5 * (values[1:] + values[:-1]) * np.diff(time_s)
    running = np.concatenate(([0.0], np.cumsum(steps)))
    return np.diff(np.interp(t_u, time_s, running))


#: the bound's engine decisions a coast-and-brake share is split by (``engine_mode``)
ENGINE_MODE_NAMES = {
    MODE_OFF: "the bound's engine stopped",
    MODE_FUELLED: "the bound's engine fuelled",
    MODE_FUEL_CUT: "the bound's fuel cut",
}


def coast_share_name(mode: int) -> str:
    """The ``phase`` of the coast-and-brake share where the bound's engine ``mode`` was."""
    return f"{PHASE_NAMES[PHASE_COAST_BRAKE]}, {ENGINE_MODE_NAMES[mode]}"


@dataclass(frozen=True)
class ScoreShare:
    """One part of a score: the run's fuel (or battery energy) beside the bound's on the steps
    of one phase of the cycle's demand (:data:`hevsim.optimal.dp.PHASE_NAMES`), or, for
    coasting and braking, on those where the bound stopped the engine, fuelled it or cut its
    fuel (``phase`` "coast and brake, the bound's fuel cut" ...).

    Attributes
    ----------
    phase : str
    seconds : float
        the steps' length [s]
    forward, bound : float
        the run's and the bound's fuel [kg] (battery terminal energy [kWh] for a BEV)
    """

    phase: str
    seconds: float
    forward: float
    bound: float


@dataclass(frozen=True)
class Score:
    """A run against its bound.

    Attributes
    ----------
    forward : float
        the run's fuel [kg] (battery terminal energy [kWh] for a BEV)
    bound : float
        the least the same vehicle can use on the same cycle, same SOC at start and end
    excess : float
        ``forward / bound - 1`` [-]
    quantity : str
        what is compared ("fuel_kg" or "battery_terminal_kwh")
    optimal : OptimalResult
        the bound, with its trace and decisions
    caveat : str
        what the bound does not share with the run ("" when nothing): the bound is computed
        warm, at the default ambient, so a cold start's or another ambient's cost counts as
        the strategy's distance from optimal
    """

    forward: float
    bound: float
    excess: float
    quantity: str
    optimal: OptimalResult
    caveat: str = ""
    run: Any = field(default=None, repr=False, compare=False)

    @property
    def label(self) -> str:
        """``"within 7.3 % of optimal"`` (``"... (starts paid)"`` against a bound that pays for
        its engine starts, :attr:`OptimalSettings.paid_starts`)."""
        paid = " (starts paid)" if self.optimal.settings.paid_starts else ""
        return f"within {100.0 * self.excess:.1f} % of optimal{paid}"

    def by_phase(self) -> list[ScoreShare]:
        """Where the run spends what the bound does not: the run's fuel beside the bound's on
        the bound's steps (``dt_s``) of each phase of the cycle's demand — standstill, traction
        (the wheels need a driving force), coast and brake (a braking one) — and the coast and
        brake split by the bound's engine decision where it has one.

        The run's share of a step is the difference of its cumulative fuel (``fuel_mass_kg``)
        at the step's ends, or of its battery power's integral for a BEV, so the run's shares
        add up to its fuel as logged; the bound's add up to the bound.
        """
        if self.run is None:
            raise ValueError("by_phase: this Score has no run (made by hevsim.score, it has)")
        bound = self.optimal
        t_u = np.asarray(bound.time_s, dtype=float)
        dt = np.diff(t_u)
        phase = np.asarray(bound["demand_phase"])
        time_s = np.asarray(self.run.time_s, dtype=float)
        if self.quantity == "fuel_kg":
            cumulative = np.asarray(self.run["fuel_mass_kg"], dtype=float)
            run_step = np.diff(np.interp(t_u, time_s, cumulative))
            bound_step = np.asarray(bound["fuel_rate_kg_s"]) * dt
        else:
            run_step = step_integrals(time_s, self.run["battery_power_w"], t_u) / J_PER_KWH
            bound_step = np.asarray(bound["battery_power_w"]) * dt / J_PER_KWH

        def share(label, on):
            return ScoreShare(
                label, float(dt[on].sum()), float(run_step[on].sum()), float(bound_step[on].sum())
            )

        shares = [share(name, phase == code) for code, name in PHASE_NAMES.items()]
        if "engine_mode" in bound.data:
            mode = np.asarray(bound["engine_mode"]).astype(int)
            coast = phase == PHASE_COAST_BRAKE
            for code in ENGINE_MODE_NAMES:
                on = coast & (mode == code)
                if on.any():
                    shares.append(share(coast_share_name(code), on))
        return shares


def score(result, *, settings: OptimalSettings | None = None, record: bool = False) -> Score:
    """Score a run against the dynamic-programming bound of its vehicle and cycle.

    Parameters
    ----------
    result : Result
        any run (built-in strategy, Python controller or FMU)
    settings : OptimalSettings, optional
        the bound's grids (default :data:`SCORE_SETTINGS`)
    record : bool
        also write the figures into ``result.summary``: ``optimal_fuel_kg`` (or
        ``optimal_battery_terminal_kwh``) and ``forward_excess`` (fraction)

    Returns
    -------
    Score
    """
    s = result.summary
    settings = settings or SCORE_SETTINGS
    soc = {}
    if "soc_initial" in s:
        soc = {"initial_soc": float(s["soc_initial"])}
    if "fuel_kg" in s:
        if "soc_final" in s:
            soc["final_soc"] = float(s["soc_final"])
        bound = optimal(result.vehicle, result.cycle, settings=settings, **soc)
        forward = float(s["fuel_kg"])
        best = float(bound.summary["fuel_kg"])
        quantity = "fuel_kg"
    else:
        bound = optimal(result.vehicle, result.cycle, settings=settings, **soc)
        forward = float(s["battery_terminal_wh_per_km"]) * float(s["distance_km"]) / 1000.0
        best = float(bound.summary["battery_terminal_kwh"])
        quantity = "battery_terminal_kwh"
    excess = forward / best - 1.0 if best > 0 else float("nan")
    caveat = thermal_caveat(result.config)
    if record:
        result.summary[f"optimal_{quantity}"] = best
        result.summary["forward_excess"] = excess
    return Score(forward, best, excess, quantity, bound, caveat, result)


def thermal_caveat(config) -> str:
    """What a run's start temperature and ambient do that the (warm, default-ambient) bound
    does not see; "" for a hot run at the default ambient."""
    parts = []
    if config.initial_temperature_c is not None:
        parts.append(f"started cold at {config.initial_temperature_c:g} °C")
    if config.ambient != type(config.ambient)():
        parts.append(
            f"ambient {config.ambient.temperature_c:g} °C, {config.ambient.pressure_kpa:g} kPa"
        )
    if not parts:
        return ""
    return "the bound is warm at the default ambient; this run " + " and ".join(parts)
