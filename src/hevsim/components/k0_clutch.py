"""Disconnect clutch K0 of a P2 hybrid: a wet multi-plate clutch between the engine and the
electric machine (parameters).

The clutch passes the torque its engagement allows: locked, whatever keeps the two shafts
together (up to its capacity); slipping, ``T_K0 = c T_cap sign(w_e - w_m)`` with ``c`` its
engagement after a first-order actuator lag. It opens to let the car drive electrically with
the engine stopped, and slips to crank the engine with the machine (the start torque), then
locks once the fuelled engine has reached the machine's speed.

References
----------
.. [1] Ford Motor Co., "Modular Hybrid Transmission" (10R60 MHT / 10R80 MHT): a wet
   disconnect clutch between the V6 and the 35 kW machine, engine starts by the machine.
.. [2] H. Naunheimer et al., *Automotive Transmissions*, 2nd ed., Springer 2011, §9.3
   (wet multi-plate clutches: friction coefficient 0.10-0.14, actuation 50-200 ms).
"""

from __future__ import annotations

from pydantic import Field, model_validator

from ..params import Params


class K0ClutchParams(Params):
    """The disconnect clutch K0 and its engine-start settings."""

    capacity_n_m: float = Field(
        ...,
        gt=0.0,
        le=5000.0,
        description="torque capacity fully engaged [N m]; above the engine's peak torque",
    )
    time_constant_s: float = Field(
        0.08, gt=0.0, le=2.0, description="first-order lag of the engagement actuator [s]"
    )
    start_torque_n_m: float = Field(
        90.0,
        gt=0.0,
        le=1000.0,
        description="slip torque K0 carries while the machine cranks the engine [N m]",
    )
    lock_slip_rpm: float = Field(
        20.0,
        gt=0.0,
        le=500.0,
        description="a slipping K0 locks at a communication point once the slip is below "
        "this (or has changed sign) and the capacity holds the locked torque [rpm]",
    )
    mass_kg: float = Field(8.0, ge=0.0, le=100.0, description="clutch and its housing [kg]")

    @model_validator(mode="after")
    def _start_within_capacity(self) -> K0ClutchParams:
        if self.start_torque_n_m >= self.capacity_n_m:
            raise ValueError(
                f"k0_clutch.start_torque_n_m ({self.start_torque_n_m}) must be below "
                f"k0_clutch.capacity_n_m ({self.capacity_n_m})"
            )
        return self
