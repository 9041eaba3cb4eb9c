"""Launch clutch of a dual-clutch gearbox or an automated manual (parameters).

A friction clutch between the engine and the gearbox input in place of a torque converter:

    T_c = c T_cap sat((w_e - w_in) / w_reg)

``c`` the engagement (the TCU's command through a first-order apply lag, released at once),
``T_cap`` the capacity fully applied and ``w_reg`` the regularised slip band (the controlled
micro-slip of a closed wet clutch; a dry clutch's pressure plate in the AMT). Its slip loss
``T_c (w_e - w_in)`` is booked in the audit as ``lockup_clutch_loss_j``.

Launch control (the TCU, at its own rate): below the closing speed the clutch torque follows
the engine speed, ``T_c = K (w_e - w_0)`` with ``w_0`` = ``launch_speed_rpm`` and ``K`` such
that the clutch takes the engine's peak torque at ``launch_speed_full_rpm``: the engine settles
where the clutch takes what it gives (a governor, as a torque converter's capacity is, and free
of the engine-clutch-driver oscillation a clutch torque fed forward from the engine's request
shows), and the car pulls away on the slipping clutch. Once the slip is within twice the slip
band the clutch closes; it opens again when the input shaft falls below 0.9 x idle speed (the
car coasting to a stop) or when nothing is asked of the engine. The command moves over its
range in no less than four apply lags.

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
        1000.0,
        ge=500.0,
        le=4000.0,
        description="engine speed where the clutch starts to take torque [rpm]",
    )
    launch_speed_full_rpm: float = Field(
        2500.0, ge=500.0, le=6000.0, description="engine speed of a full-load launch [rpm]"
    )
    mass_kg: float = Field(
        10.0, ge=0.0, le=200.0, description="clutch(es) and actuator, beyond the gearbox [kg]"
    )

    @model_validator(mode="after")
    def _launch_speeds(self) -> LaunchClutchParams:
        if self.launch_speed_full_rpm < self.launch_speed_rpm + 200.0:
            raise ValueError(
                f"launch_speed_full_rpm ({self.launch_speed_full_rpm}) must lie at least 200 rpm "
                f"above launch_speed_rpm ({self.launch_speed_rpm})"
            )
        return self
