"""Parameters of a series hybrid's supervisory controller (ours): traction and regeneration
through the traction motor, and the genset's power, on/off and speed control.

Strategies (``strategy``):

* ``ecms``: each 8 ms tick the genset power (off, or a point of its best-efficiency line)
  that minimises fuel power + ``s`` x battery chemical power, with the equivalence factor
  ``s = s0 + K (SOC_target - SOC)``.
* ``thermostat``: the genset starts below ``soc_low`` and stops above ``soc_high``; while on it
  follows the bus demand plus a charge term proportional to the SOC deficit (a power follower
  inside the SOC band).

Both keep the genset on at least ``genset_min_on_s`` and off at least ``genset_min_off_s``
(no chattering), except that it starts at once when the bus needs more than the battery can
give, and stops at once above ``soc_max_force_off``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .ev_supervisor import EvSupervisorParams


class SeriesSupervisorParams(EvSupervisorParams):
    """Traction, regeneration and genset control of a series hybrid (braking and
    regeneration as a battery-electric vehicle's)."""

    strategy: Literal["ecms", "thermostat"] = Field(
        "ecms", description="Genset power strategy: 'ecms' or 'thermostat' (power follower)"
    )
    soc_target: float = Field(0.55, gt=0.0, lt=1.0, description="SOC the strategy sustains [-]")
    soc_low: float = Field(
        0.45, gt=0.0, lt=1.0, description="The genset starts below this SOC (both strategies) [-]"
    )
    soc_high: float = Field(
        0.65, gt=0.0, lt=1.0, description="Thermostat: the genset stops above this SOC [-]"
    )
    soc_max_force_off: float = Field(
        0.75, gt=0.0, le=1.0, description="The genset stops above this SOC, whatever its timer [-]"
    )
    genset_min_on_s: float = Field(
        10.0, ge=0.0, le=600.0, description="Least time the genset runs once started [s]"
    )
    genset_min_off_s: float = Field(
        5.0, ge=0.0, le=600.0, description="Least time the genset stays off once stopped [s]"
    )
    genset_min_power_w: float = Field(
        3000.0, ge=0.0, le=200e3, description="Least electrical power asked of a running genset [W]"
    )
    genset_min_speed_rpm: float = Field(
        1200.0, gt=0.0, le=10000.0, description="Low end of the genset's operating line [rpm]"
    )
    genset_max_speed_rpm: float = Field(
        4500.0, gt=0.0, le=12000.0, description="High end of the genset's operating line [rpm]"
    )
    genset_speed_rate_rpm_s: float = Field(
        1500.0, gt=0.0, le=20000.0, description="Rate limit of the genset speed target [rpm/s]"
    )
    genset_power_filter_s: float = Field(
        1.0, ge=0.0, le=30.0, description="First-order filter on the genset power request [s]"
    )
    genset_speed_kp_n_m_per_rad_s: float = Field(
        2.0, gt=0.0, le=100.0, description="Generator speed control, proportional [N m per rad/s]"
    )
    genset_speed_ki_n_m_per_rad: float = Field(
        5.0, ge=0.0, le=1000.0, description="Generator speed control, integral [N m per rad]"
    )
    ecms_equivalence_factor: float = Field(
        3.0, gt=0.0, le=10.0, description="ECMS: s0, fuel energy per battery energy [-]"
    )
    ecms_soc_gain: float = Field(
        20.0, ge=0.0, le=500.0, description="ECMS: K, change of s per unit SOC error [-]"
    )
    ecms_s_min: float = Field(1.0, gt=0.0, le=10.0, description="ECMS: lowest s [-]")
    ecms_s_max: float = Field(6.0, gt=0.0, le=20.0, description="ECMS: highest s [-]")
    thermostat_charge_gain_w: float = Field(
        100e3, ge=0.0, le=2e6, description="Thermostat: charge power per unit SOC deficit [W]"
    )

    @model_validator(mode="after")
    def _ordered(self) -> SeriesSupervisorParams:
        if not self.soc_low < self.soc_target < self.soc_high <= self.soc_max_force_off:
            raise ValueError(
                "need soc_low < soc_target < soc_high <= soc_max_force_off; got "
                f"{self.soc_low}, {self.soc_target}, {self.soc_high}, {self.soc_max_force_off}"
            )
        if not self.genset_min_speed_rpm < self.genset_max_speed_rpm:
            raise ValueError(
                f"genset_min_speed_rpm ({self.genset_min_speed_rpm}) must be below "
                f"genset_max_speed_rpm ({self.genset_max_speed_rpm})"
            )
        if not self.ecms_s_min < self.ecms_s_max:
            raise ValueError("ecms_s_min must be below ecms_s_max")
        return self
