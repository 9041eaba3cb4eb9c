"""Stepped gearbox: N forward ratios, a load efficiency per gear and a spin loss, the shift
kind, and the final drive (parameters).

``kind`` says how it is launched and shifted:

* ``"automatic"`` -- a planetary automatic behind a torque converter, clutch-to-clutch shifts;
* ``"dct"`` -- a dual-clutch gearbox: no converter, the on-coming clutch slips at launch
  (``[launch_clutch]``), clutch-to-clutch shifts as the automatic's (one clutch per half
  gearbox, the next gear preselected);
* ``"amt"`` -- an automated manual: one dry clutch (``[launch_clutch]``) and synchronisers; a
  shift interrupts the torque: engine torque ramped down over ``torque_phase_s``, clutch open,
  the synchroniser brings the input shaft to the new gear over ``inertia_phase_s``, clutch closed
  and torque ramped up again over ``torque_phase_s``.

Loss at the gearbox input, whatever the direction of the power:

    T_loss = (T_spin0 + c_spin w_in) s(w_in) + (1 - eta_i) |T_in|

``T_spin0 + c_spin w_in`` is the drag of the pump, the open clutches and the bearings, ``eta_i``
the mesh efficiency of gear ``i`` and ``s`` the regularised sign of the input speed. A shift is
clutch-to-clutch: in the *torque phase* (upshifts under power) the on-coming clutch takes over
the input torque from the off-going one while the input still turns at the old gear's speed;
in the *inertia phase* one slipping clutch brings the input to the new gear's speed; then the
on-coming clutch locks. The slip energy of both phases is booked as shift loss.

References
----------
.. [1] Mazda Motor Corp., SKYACTIV-DRIVE 6-speed automatic (CX-5 2.5 L, 2017-2022 press and
   specification sheets): ratios 3.552 / 2.022 / 1.452 / 1.000 / 0.708 / 0.599, final drive
   4.624 (front-drive).
.. [2] H. Naunheimer et al., *Automotive Transmissions*, 2nd ed., Springer 2011, §8.2 and
   §10.3: gear-mesh efficiency 98.5-99.5 % per mesh; planetary automatic gearboxes 93-97 %
   overall at part load; drag losses of open clutches and the pump.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from ..params import Params, tuple_from_array


class GearboxParams(Params):
    """A stepped gearbox with its final drive."""

    kind: Literal["automatic", "dct", "amt"] = Field(
        "automatic",
        description="automatic (torque converter), dct (dual clutch) or amt (automated manual)",
    )
    gear_ratios: tuple[float, ...] = Field(
        ..., min_length=3, max_length=10, description="input:output speed ratio of each gear [-]"
    )
    gear_efficiencies: tuple[float, ...] = Field(
        ..., min_length=3, max_length=10, description="load efficiency of each gear [-]"
    )
    spin_loss_torque_n_m: float = Field(
        1.5, ge=0.0, le=50.0, description="speed-independent drag at the input [N m]"
    )
    spin_loss_n_m_per_krpm: float = Field(
        1.0, ge=0.0, le=50.0, description="drag growing with input speed [N m per 1000 rpm]"
    )
    final_drive_ratio: float = Field(..., gt=1.0, le=10.0, description="final drive [-]")
    final_drive_efficiency: float = Field(
        0.98, gt=0.8, le=1.0, description="final drive and differential [-]"
    )
    output_inertia_kg_m2: float = Field(
        0.05, ge=0.0, le=5.0, description="gearbox output side, before the final drive [kg m2]"
    )
    torque_phase_s: float = Field(
        0.15,
        gt=0.0,
        le=2.0,
        description="torque phase of an upshift under power [s] (AMT: each torque ramp)",
    )
    inertia_phase_s: float = Field(
        0.35,
        gt=0.0,
        le=3.0,
        description="inertia phase: the input speed moves to the new gear [s] (AMT: the "
        "synchroniser's time)",
    )
    mass_kg: float = Field(80.0, ge=0.0, le=500.0, description="gearbox dry mass [kg]")

    _arrays = field_validator("gear_ratios", "gear_efficiencies", mode="before")(tuple_from_array)

    @model_validator(mode="after")
    def _ratios(self) -> GearboxParams:
        r = self.gear_ratios
        if len(self.gear_efficiencies) != len(r):
            raise ValueError(
                f"gear_efficiencies has {len(self.gear_efficiencies)} values for "
                f"{len(r)} gear_ratios"
            )
        if any(a <= b for a, b in zip(r, r[1:], strict=False)) or r[-1] <= 0.0:
            raise ValueError(f"gear_ratios must be positive and strictly falling, got {r}")
        if any(not 0.8 < e <= 1.0 for e in self.gear_efficiencies):
            raise ValueError(
                f"gear_efficiencies must lie in (0.8, 1], got {self.gear_efficiencies}"
            )
        return self

    @property
    def is_automatic(self) -> bool:
        """True for a planetary automatic behind a torque converter."""
        return self.kind == "automatic"

    @property
    def n_gears(self) -> int:
        """Number of forward gears."""
        return len(self.gear_ratios)
