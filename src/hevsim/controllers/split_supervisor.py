"""Parameters of a power-split hybrid's supervisory controller (ours, issue 14): the engine's
on/off and operating point by an equivalent-consumption choice, MG1's speed control of the
engine through the sun, MG2 for the rest of the wheel torque and for regeneration."""

from __future__ import annotations

from pydantic import Field, model_validator

from ..params import Params


class PowerSplitSupervisorParams(Params):
    """Strategy and local-controller settings of a power-split."""

    soc_target: float = Field(0.60, ge=0.0, le=1.0, description="[-] SOC the ECMS sustains")
    ecms_equivalence_factor: float = Field(2.5, gt=0.0, le=10.0, description="[-] s0")
    ecms_soc_gain: float = Field(20.0, ge=0.0, le=1000.0, description="[-] ds/dSOC")
    soc_engine_on: float = Field(
        0.45, ge=0.0, le=1.0, description="[-] below this SOC the engine does not stop"
    )
    ev_max_speed_km_h: float = Field(
        70.0, ge=0.0, le=200.0, description="[km/h] above this speed the engine runs"
    )
    engine_min_on_s: float = Field(
        3.0, ge=0.0, le=60.0, description="[s] shortest run of the engine once started"
    )
    engine_min_off_s: float = Field(
        1.0, ge=0.0, le=60.0, description="[s] shortest stop of the engine once stopped"
    )
    engine_start_speed_rpm: float = Field(
        1000.0, ge=100.0, le=3000.0, description="[rpm] fuel on above this when MG1 cranks"
    )
    engine_speed_rate_up_rpm_s: float = Field(
        2000.0, gt=0.0, le=1e5, description="[rpm/s] rise-rate limit of the engine speed target"
    )
    engine_speed_rate_down_rpm_s: float = Field(
        2000.0, gt=0.0, le=1e5, description="[rpm/s] fall-rate limit of the engine speed target"
    )
    power_filter_s: float = Field(
        1.0, gt=0.0, le=10.0, description="[s] filter on the wheel power that picks P_engine"
    )
    speed_kp_n_m_per_rad_s: float = Field(
        4.0, gt=0.0, le=200.0, description="MG1 speed loop, carrier torque per rad/s of error"
    )
    speed_ki_n_m_per_rad: float = Field(
        8.0, ge=0.0, le=2000.0, description="MG1 speed loop, carrier torque per rad of error"
    )
    max_brake_torque_n_m: float = Field(
        5000.0, gt=0.0, le=1e5, description="[N m] friction brakes at full pedal, all wheels"
    )
    regen_min_vehicle_speed_km_h: float = Field(
        5.0, ge=0.0, le=100.0, description="[km/h] no regeneration below this speed"
    )
    coast_regen_force_n: float = Field(
        150.0, ge=0.0, le=5000.0, description="[N] MG2's drag with both pedals released"
    )

    @model_validator(mode="after")
    def _rates(self) -> PowerSplitSupervisorParams:
        if self.soc_engine_on > self.soc_target:
            raise ValueError(
                f"soc_engine_on ({self.soc_engine_on}) must not exceed soc_target "
                f"({self.soc_target})"
            )
        return self
