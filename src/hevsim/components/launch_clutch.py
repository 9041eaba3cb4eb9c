"""Launch clutch of a dual-clutch gearbox or an automated manual (parameters).

A friction clutch between the engine and the gearbox input in place of a torque converter:

    T_c = c T_cap sat((w_e - w_in) / w_reg)

``c`` the engagement (the TCU's command through a first-order apply lag, released at once),
``T_cap`` the capacity fully applied and ``w_reg`` the regularised slip band (the controlled
micro-slip of a closed wet clutch; a dry clutch's pressure plate in the AMT). Its slip loss
``T_c (w_e - w_in)`` is booked in the audit as ``lockup_clutch_loss_j``.

Launch control (the TCU, at its own rate): below the closing speed the clutch is torque-
controlled, ``T_c = T_e,req + K (w_e - w_launch)``, so the engine runs up to its launch speed
``w_launch`` (from ``launch_speed_rpm`` at no torque to ``launch_speed_full_rpm`` at full load)
and the car pulls away on the slipping clutch; once the slip is within twice the slip band the
clutch closes, and it opens again when the input shaft falls below the idle speed (the car
coasting to a stop) or when nothing is asked of the engine at standstill.

References
----------
.. [1] H. Naunheimer et al., *Automotive Transmissions*, 2nd ed., Springer 2011, §9.2 (launch
   elements: dry and wet clutches, launch control) and §12.5 (dual-clutch and automated manual
   shifts).
"""

from __future__ import annotations

from pydantic import Field, model_validator

from ..params import Params


class LaunchClutchParams(Params):
    """The launch clutch of a DCT or an AMT and its launch control."""

    capacity_n_m: float = Field(
        ..., gt=0.0, le=5000.0, description="torque capacity fully applied [N m]"
    )
    slip_band_rpm: float = Field(
        30.0, gt=1.0, le=500.0, description="slip at which it reaches its capacity [rpm]"
    )
    time_constant_s: float = Field(
        0.05, gt=0.0, le=2.0, description="apply lag [s]; release is immediate"
    )
    driven_inertia_kg_m2: float = Field(
        0.03,
        gt=0.0,
        le=2.0,
        description="clutch disc(s) and gearbox input shaft(s), turning with the input [kg m2]",
    )
    launch_speed_rpm: float = Field(
        1100.0, ge=500.0, le=4000.0, description="engine speed held at a gentle launch [rpm]"
    )
    launch_speed_full_rpm: float = Field(
        2500.0, ge=500.0, le=6000.0, description="engine speed held at a full-load launch [rpm]"
    )
    launch_gain_n_m_per_rpm: float = Field(
        0.15,
        gt=0.0,
        le=10.0,
        description="clutch torque added per rpm of engine speed above the launch speed [N m/rpm]",
    )
    mass_kg: float = Field(
        10.0, ge=0.0, le=200.0, description="clutch(es) and actuator, beyond the gearbox [kg]"
    )

    @model_validator(mode="after")
    def _launch_speeds(self) -> LaunchClutchParams:
        if self.launch_speed_full_rpm < self.launch_speed_rpm:
            raise ValueError(
                f"launch_speed_full_rpm ({self.launch_speed_full_rpm}) must not lie below "
                f"launch_speed_rpm ({self.launch_speed_rpm})"
            )
        return self
