"""Parameters of the supervisory controller (SCU) and local controllers (ECU, MCU, BCU, TCU)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..params import Params


class ControllerRates(Params):
    """Controller periods (paper §4.2): ECU, MCU and BCU at 1 kHz; TCU and SCU at 8 ms."""

    driver_period_s: float = Field(0.001, gt=0.0, le=1.0, description="[s] driver PID")
    local_period_s: float = Field(0.001, gt=0.0, le=1.0, description="[s] ECU, MCU, BCU")
    tcu_period_s: float = Field(0.008, gt=0.0, le=1.0, description="[s] TCU")
    scu_period_s: float = Field(0.008, gt=0.0, le=1.0, description="[s] SCU")


#: Supervisor fields that act only on a hybrid (ISA and battery), by strategy: a vehicle that
#: cannot use one refuses any value but its default (see ``VehicleConfig``), so that every key
#: of a file does something or is refused.
HYBRID_ONLY_FIELDS = (
    "soc_target",
    "idle_stop",
    "idle_stop_min_soc",
    "engine_start_speed_rpm",
    "engine_off_vehicle_speed_km_h",
    "regen_min_vehicle_speed_km_h",
)
STRATEGY_FIELDS = {
    # the hybrid strategies cut fuel on every overrun (the ISA regenerates meanwhile)
    "baseline": ("fuel_cut_min_vehicle_speed_km_h", "fuel_cut_delay_s"),
    "ecms": ("ecms_equivalence_factor", "ecms_soc_gain"),
    "rule_based": ("rule_charge_gain_n_m", "rule_assist_fraction"),
}


class SupervisorParams(Params):
    """Supervisory strategy and local-controller settings.

    ``strategy`` is ``"baseline"`` (no ISA) or, for the hybrid, ``"ecms"`` (equivalent
    consumption minimisation with an SOC-adaptive equivalence factor) or ``"rule_based"``.
    The fields of :data:`HYBRID_ONLY_FIELDS` and :data:`STRATEGY_FIELDS` may differ from their
    defaults only on a vehicle whose powertrain and strategy use them.
    """

    strategy: Literal["baseline", "ecms", "rule_based"] = "baseline"
    gear_choice: Literal["schedule", "ecms"] = Field(
        "schedule",
        description="who picks a stepped gearbox's gear: the shift schedule, or (on the P2 "
        "hybrid) the ECMS beside its engine-machine split",
    )
    max_brake_torque_n_m: float = Field(
        8000.0, gt=0.0, le=1e5, description="[N m] at the wheels, all four (about 1 g at 2200 kg)"
    )
    fuel_cut_speed_rpm: float = Field(
        1100.0, ge=0.0, le=8000.0, description="[rpm] engine speed held on overrun with fuel cut"
    )
    fuel_resume_speed_rpm: float = Field(
        950.0, ge=0.0, le=8000.0, description="[rpm] fuel comes back below this speed"
    )
    fuel_cut_min_vehicle_speed_km_h: float = Field(
        10.0, ge=0.0, le=200.0, description="[km/h] no fuel cut below this vehicle speed"
    )
    fuel_cut_delay_s: float = Field(
        0.5,
        ge=0.0,
        le=10.0,
        description="[s] the accelerator released this long before the overrun fuel cut",
    )
    idle_kp_n_m_per_rad_s: float = Field(2.0, ge=0.0, le=100.0, description="ECU idle control")
    idle_ki_n_m_per_rad: float = Field(10.0, ge=0.0, le=1000.0, description="ECU idle control")
    governor_gain_n_m_per_rad_s: float = Field(
        1.5, ge=0.0, le=100.0, description="SCU engine-speed governor on the torque request"
    )
    engine_speed_rate_up_rpm_s: float = Field(
        1500.0, gt=0.0, le=1e5, description="[rpm/s] rise-rate limit of the engine speed target"
    )
    engine_speed_rate_down_rpm_s: float = Field(
        3000.0, gt=0.0, le=1e5, description="[rpm/s] fall-rate limit of the engine speed target"
    )
    power_filter_s: float = Field(
        0.5,
        gt=0.0,
        le=10.0,
        description="[s] filter on the wheel-power demand that picks the engine speed (ours)",
    )
    stratified_torque_margin: float = Field(
        0.0,
        ge=0.0,
        lt=1.0,
        description="[-] the engine's operating line is planned this share below the stratified "
        "charge's BMEP limit, so the torque a transient adds stays stratified (ours)",
    )
    # hybrid
    soc_target: float = Field(0.60, ge=0.0, le=1.0, description="[-] SOC target (paper §5.2)")
    # the paper's hybrid's (hev.toml, by its rule), so that its file, at the defaults, may
    # switch to the rule-based strategy with one key
    ecms_equivalence_factor: float = Field(2.3, gt=0.0, le=10.0, description="[-] s0")
    ecms_soc_gain: float = Field(20.0, ge=0.0, le=1000.0, description="[-] ds/dSOC")
    idle_stop: bool = True
    idle_stop_min_soc: float = Field(
        0.45, ge=0.0, le=1.0, description="[-] below this SOC the engine keeps running"
    )
    engine_start_speed_rpm: float = Field(
        700.0, ge=100.0, le=3000.0, description="[rpm] fuel on above this speed when cranking"
    )
    engine_off_vehicle_speed_km_h: float = Field(
        8.0, ge=0.0, le=100.0, description="[km/h] idle stop below this speed when braking"
    )
    regen_min_vehicle_speed_km_h: float = Field(
        5.0, ge=0.0, le=100.0, description="[km/h] no regeneration below this speed"
    )
    rule_charge_gain_n_m: float = Field(
        1000.0, ge=0.0, le=1e4, description="[N m per unit SOC error] rule-based charge torque"
    )
    rule_assist_fraction: float = Field(
        0.85, ge=0.0, le=1.0, description="[-] rule-based: assist above this share of full load"
    )
