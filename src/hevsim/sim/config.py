"""Settings of one simulation run (not of the vehicle)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from ..errors import ConfigurationError
from ..params import Params

#: the fast fidelity's communication interval [s]
FAST_INTERVAL_S = 0.004
#: the fast fidelity's solver: one fixed Heun step per interval
FAST_SOLVER = "heun"


#: the default ambient: the conditions the vehicle files' air density (ADVISOR's 1.2 kg/m^3)
#: stands for, about 20 °C at sea level; a run at these conditions is the run before the
#: ambient became an input
DEFAULT_AMBIENT_TEMPERATURE_C = 20.0
DEFAULT_AMBIENT_PRESSURE_KPA = 101.325


class Ambient(Params):
    """The air around the car: temperature and pressure (the density follows from them).

    Constant over the run here; a cycle file may give them per time or distance instead.
    """

    temperature_c: float = Field(
        DEFAULT_AMBIENT_TEMPERATURE_C, ge=-40.0, le=55.0, description="ambient temperature [°C]"
    )
    pressure_kpa: float = Field(
        DEFAULT_AMBIENT_PRESSURE_KPA,
        ge=50.0,
        le=110.0,
        description="ambient pressure [kPa]; 101.325 at sea level, about 84 at 1600 m",
    )

    @property
    def temperature_k(self) -> float:
        return self.temperature_c + 273.15

    @property
    def pressure_pa(self) -> float:
        return self.pressure_kpa * 1e3


class SimulationConfig(Params):
    """How a run is integrated, logged and judged.

    The communication interval is the co-simulation step of paper §4.2 (1 ms); controller
    periods come from the vehicle file and must be whole multiples of it.

    Fidelity
    --------
    ``fidelity="full"`` (the default) is the paper's co-simulation: a 1 ms communication
    interval, every controller at the vehicle file's period, the plant integrated between
    communication points by the adaptive Heun–Euler 2(1) pair (``rtol``, ``max_substeps``), or
    by fixed-step RK4 with ``solver="rk4"``.

    ``fidelity="fast"`` trades a stated accuracy for run time (measured 3.2-3.8x faster,
    warm, FTP-75, on the three built-in vehicles; ``benchmarks/bench_fidelity.py``). It does
    exactly three things:

    * the communication interval is 4 ms (``FAST_INTERVAL_S``) instead of 1 ms;
    * the driver and the local units (ECU, MCU, BCU), 1 kHz in the vehicle files, run once per
      4 ms interval: any controller period shorter than the interval is raised to it, and every
      longer one (TCU and SCU, 8 ms) must still be a whole multiple of 4 ms;
    * the plant takes one fixed Heun step (explicit trapezoidal predictor-corrector, two
      derivative evaluations, second order) per interval: ``solver="heun"``; there is no error
      control, so ``rtol``, ``max_substeps`` and ``rk4_substeps`` are ignored.

    Events (clutch lock and unlock, standstill clamps), the strategies and the log are the same
    code, evaluated at the (coarser) communication points. Measured against ``"full"`` on every
    built-in cycle for every built-in vehicle (``tests/test_fidelity.py``: one run each, no SOC
    correction), worst over the cycles: fuel economy within 0.18 % (baseline, FTP-75; the HEV
    within 0.04 %), the BEV's energy consumption within 0.02 %, final SOC within 1e-4, the rms
    speed error within 0.001 km/h and its peak within 0.01 km/h; the energy audit's residual
    stays below 1e-6 of the fuel (battery) energy. The stepped gearboxes (``cx5_at``,
    ``cla250_dct``; the lock-up's slip loop taken exactly over the step,
    ``automatic_kernels.fast_lockup``) within 0.11 % and 0.04 km/h. The series hybrid
    (``note_epower``) passes on every cycle, the power split (``prius``) on all but WLTC 3b,
    where its fast run starts the engine once more (60 against 59) and ends 2.5e-3 lower in
    SOC (fuel +0.10 %); the paper's hybrid on all but LA92, where its fast run ends 6.3e-4
    lower in SOC (fuel +0.003 %, the same engine starts). The P2 hybrid (``explorer_hev``) is
    outside the tolerance on US06, WLTC 3b, JP 10-15, SC03 and LA92 (fuel up to 1.4 %): its
    ECMS's threshold decisions diverge under any change of the integration, the full
    fidelity's own ``rtol`` and RK4 included (``tests/test_fidelity.py``, ``P2_DIVERGENT``,
    ``POWER_SPLIT_DIVERGENT`` and ``HEV_FAST_SOC``).
    The test holds fuel economy and energy consumption to 0.3 %, final SOC to 5e-4, the rms
    speed error to 0.01 km/h, its peak to 0.05 km/h and the audit residual to 1e-4.

    Measured and not taken (same comparison, worst cycle): one explicit Euler step per interval
    missed fuel by 0.37 % at 2 ms (US06; about 2.7x faster) and 0.19 % at 1 ms (only 1.6x);
    Heun at 2 ms kept 0.16 % for about 2x; Heun at 8 ms kept 0.22 % for 5-7x, too close to
    the aim and it would demand 8 ms multiples of every controller. Running the 1 kHz
    controllers at 2 ms alone moves fuel by at most 0.03 %: the integrator sets the error.

    With ``fidelity="fast"`` leave ``solver`` and ``communication_interval_s`` unset (they take
    ``"heun"`` and 0.004 s), or give exactly those values; any other value is refused rather
    than silently overridden, since the tolerance above is measured for that pair only.
    ``solver="heun"`` with ``fidelity="full"`` is refused too. ``SimulationConfig`` round-trips
    through ``model_dump`` (``.hevsim`` files, sweep and FMU configurations) in both fidelities.
    """

    fidelity: Literal["full", "fast"] = Field(
        "full",
        description=(
            "'full': today's run (1 ms interval, adaptive or rk4 solver, controllers at the "
            "file's periods); 'fast': 4 ms interval, one fixed Heun step per interval, 1 kHz "
            "controllers at 4 ms (about 3x faster; measured on every built-in cycle and "
            "vehicle: fuel economy within 0.18 %, BEV energy within 0.02 %, final SOC within "
            "1e-4 of 'full')"
        ),
    )
    communication_interval_s: float = Field(
        0.001, gt=0.0, le=0.1, description="[s] controller/plant exchange interval"
    )
    log_interval_s: float | None = Field(
        0.1, gt=0.0, le=60.0, description="[s] logging interval; None logs every interval"
    )
    solver: Literal["adaptive", "rk4", "heun"] = Field(
        "adaptive",
        description=(
            "plant integrator between communication points: 'adaptive' (Heun-Euler 2(1) with "
            "error control) or 'rk4' (fixed) at full fidelity; 'heun' (one fixed step per "
            "interval) is the fast fidelity's and is set by it"
        ),
    )
    rtol: float = Field(1e-4, gt=0.0, le=1e-2, description="relative tolerance (adaptive)")
    max_substeps: int = Field(
        64, ge=1, le=100000, description="adaptive solver: most substeps per interval"
    )
    rk4_substeps: int = Field(1, ge=1, le=10000, description="rk4: steps per interval")
    trace_tolerance_km_h: float | None = Field(
        None,
        gt=0.0,
        le=100.0,
        description="[km/h] speed error counted as a trace miss; None takes the cycle's own",
    )
    on_trace_miss: Literal["warn", "raise", "ignore"] = "warn"
    initial_soc: float | None = Field(None, ge=0.0, le=1.0, description="override the file's")
    soc_correction: Literal["regression", "none"] = Field(
        "regression",
        description=(
            "hybrids: SAE J1711-style charge-sustaining correction by regressing fuel on the net "
            "battery energy over runs started at SOC - delta, SOC, SOC + delta"
        ),
    )
    soc_correction_delta: float = Field(
        0.05, gt=0.0, le=0.2, description="[-] start-SOC offset of the correction runs"
    )
    ambient: Ambient = Field(default_factory=Ambient, description="the air around the car")
    initial_temperature_c: float | None = Field(
        None,
        ge=-40.0,
        le=60.0,
        description=(
            "[°C] temperature the engine, battery and cabin start at after a soak (a cold "
            "start); None starts them warm (a hot start, as every run did before)"
        ),
    )

    @property
    def full_rate_log(self) -> bool:
        """True when every communication interval is logged."""
        return self.log_interval_s is None

    @model_validator(mode="before")
    @classmethod
    def _fast_fills_its_settings(cls, data: Any) -> Any:
        # the fast fidelity's interval and solver, where the caller left them unset
        if isinstance(data, Mapping) and data.get("fidelity") == "fast":
            data = dict(data)
            data.setdefault("solver", FAST_SOLVER)
            data.setdefault("communication_interval_s", FAST_INTERVAL_S)
        return data

    @model_validator(mode="after")
    def _fidelity_consistent(self) -> SimulationConfig:
        # refused, not overridden: the fast tolerance is measured for its own pair only
        if self.fidelity == "fast":
            if self.solver != FAST_SOLVER:
                raise ValueError(
                    f"fidelity = 'fast' integrates with solver = '{FAST_SOLVER}' (one fixed "
                    f"step per interval); solver = {self.solver!r} contradicts it: leave solver "
                    "unset, or use fidelity = 'full'"
                )
            if abs(self.communication_interval_s - FAST_INTERVAL_S) > 1e-12:
                raise ValueError(
                    f"fidelity = 'fast' runs at a {1000 * FAST_INTERVAL_S:g} ms communication "
                    f"interval, its tolerance measured there only; communication_interval_s = "
                    f"{self.communication_interval_s:g} s contradicts it: leave it unset, or "
                    "use fidelity = 'full'"
                )
        elif self.solver == FAST_SOLVER:
            raise ValueError(
                f"solver = '{FAST_SOLVER}' belongs to fidelity = 'fast'; give fidelity = 'fast' "
                "(and leave solver unset), or solver = 'adaptive' or 'rk4'"
            )
        return self

    @model_validator(mode="after")
    def _log_no_finer_than_a_step(self) -> SimulationConfig:
        # the log samples the state at communication points: a finer interval cannot be
        # honoured, and a silent clamp to one step would hide that
        if self.log_interval_s is not None and self.log_interval_s < (
            self.communication_interval_s * (1.0 - 1e-9)
        ):
            raise ValueError(
                f"log_interval_s = {self.log_interval_s:g} s is shorter than the communication "
                f"interval {self.communication_interval_s:g} s; give a multiple of it, or None "
                "to log every interval"
            )
        return self

    @classmethod
    def coerce(cls, obj: Any, where: str = "config") -> SimulationConfig:
        """A :class:`SimulationConfig` from ``None`` (the defaults), itself, or a dict of fields.

        Parameters
        ----------
        obj : SimulationConfig, mapping or None
            E.g. ``{"solver": "rk4"}``.
        where : str
            How to name the argument in messages.

        Raises
        ------
        hevsim.errors.ConfigurationError
            For anything else (``"fast"``), unknown fields or values out of range, one line per
            field, naming it, what was given and what is allowed.
        """
        if obj is None:
            return cls()
        if isinstance(obj, cls):
            return obj
        if not isinstance(obj, Mapping):
            raise ConfigurationError(
                f"{where} must be a SimulationConfig or a dict of its fields (e.g. "
                f"{{'solver': 'rk4'}}), got {type(obj).__name__} {obj!r}"
            )
        try:
            return cls(**dict(obj))
        except ValidationError as exc:
            raise ConfigurationError(describe_validation_error(exc, where)) from None
        except TypeError as exc:  # a key that is not a string
            raise ConfigurationError(f"{where}: {exc}") from None


def describe_validation_error(exc: ValidationError, where: str = "config") -> str:
    """A pydantic error as plain lines ``where.field: message, got value`` (no dump, no URL)."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err.get("loc", ()))
        key = f"{where}.{loc}" if loc else where
        msg = err.get("msg", "invalid")
        msg = msg.removeprefix("Value error, ")
        if err.get("type") == "extra_forbidden":
            lines.append(f"{key}: unknown setting")
        elif "input" in err and err.get("type") != "value_error":
            lines.append(f"{key}: {msg}, got {err['input']!r}")
        else:
            lines.append(f"{key}: {msg}")
    return "; ".join(lines)
