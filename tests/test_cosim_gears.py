"""A user's controller on the stepped gearbox (``conventional_at``, vehicle ``cx5_at``): the
architecture's own commands (engine torque, gear, lock-up, brake) and sensors (gear, shift,
turbine speed, lock-up), the built-in strategy through the step interface, bad commands, and
the plant FMU with the gear commands (issue 14)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.cosim import BuiltinSupervisor, Commands, ControllerError
from hevsim.cosim.fmi import PlantStepper, plant_signals

CONFIG = hevsim.SimulationConfig(soc_correction="none", on_trace_miss="ignore")
VEHICLE = "cx5_at"


@pytest.fixture(scope="module")
def cx5():
    return hevsim.load_vehicle(VEHICLE)


class GearRule:
    """Engine torque from the driver's wheel-torque demand through the engaged gear, the
    gear from the vehicle's light-pedal shift lines (one up above the line, one down below
    the downshift line), lock-up from 2nd gear above 20 km/h, the brakes as the driver asks."""

    name = "gear rule"
    period_s = 0.008

    def __init__(self, hold_gear: int | None = None) -> None:
        self.hold_gear = hold_gear
        self.seen = []

    def reset(self, vehicle, cycle):
        gb = vehicle.gearbox
        self.ratios = gb.gear_ratios
        self.k = gb.final_drive_ratio * gb.final_drive_efficiency
        self.up = np.array(vehicle.shift_schedule.upshift_light_km_h) / 3.6
        self.down = np.array(vehicle.shift_schedule.downshift_light_km_h) / 3.6
        self.gear = 1

    def step(self, s):
        self.seen.append(s)
        v = s.vehicle_speed_m_s
        if self.hold_gear is not None:
            self.gear = self.hold_gear
        elif self.gear < len(self.ratios) and v > self.up[self.gear - 1]:
            self.gear += 1
        elif self.gear > 1 and v < self.down[self.gear - 2]:
            self.gear -= 1
        g = self.ratios[int(s.gear) - 1]  # the torque goes through the engaged gear
        torque = s.wheel_torque_demand_n_m / (g * self.k)
        return {
            "engine_torque_n_m": min(max(torque, 0.0), s.engine_full_load_n_m),
            "gear": self.gear,
            "lockup": 1.0 if self.gear >= 2 and v > 20.0 / 3.6 else 0.0,
            "brake_torque_n_m": s.brake_torque_demand_n_m,
        }


def test_builtin_strategy_through_the_step_interface_is_bit_identical(short_cycle):
    compiled = hevsim.simulate(VEHICLE, short_cycle, CONFIG)
    stepped = hevsim.simulate(VEHICLE, short_cycle, CONFIG, controller=BuiltinSupervisor())
    assert stepped.summary["fuel_kg"] == compiled.summary["fuel_kg"]
    for name, values in compiled.data.items():
        np.testing.assert_array_equal(stepped.data[name], values, err_msg=name)


def test_a_controller_that_holds_third_gear_gets_third_gear(short_cycle):
    ctrl = GearRule(hold_gear=3)
    result = hevsim.simulate(VEHICLE, short_cycle, CONFIG, controller=ctrl)
    gear = result.data["gear"]
    t = result.data["time_s"]
    assert np.all(gear[t > 2.0] == 3.0)  # shifted 1-2-3 at the start, then held
    assert result.summary["speed_error_peak_km_h"] < result.summary["trace_tolerance_km_h"]
    late = [s for s in ctrl.seen if s.time_s > 2.0]
    assert all(s.gear == 3.0 and s.shifting == 0.0 for s in late)
    moving = [s for s in late if s.vehicle_speed_m_s > 5.0]
    assert all(s.turbine_speed_rad_s > 0.0 for s in moving)
    assert math.isnan(ctrl.seen[0].ratio) and math.isnan(ctrl.seen[0].soc)  # not offered


def test_a_controller_with_its_own_schedule_follows_ftp75(cx5):
    result = hevsim.simulate(cx5, "ftp75", CONFIG, controller=GearRule())
    s = result.summary
    assert s["speed_error_peak_km_h"] < s["trace_tolerance_km_h"]
    assert abs(s["audit_residual_fraction"]) < 1e-6
    assert set(np.unique(result.data["gear"])) == {1.0, 2.0, 3.0, 4.0, 5.0, 6.0}
    assert 3.0 < s["shifts_per_km"] < 15.0


class Faulty(GearRule):
    def __init__(self, fault):
        super().__init__()
        self.fault = fault

    def step(self, s):
        out = super().step(s)
        if s.time_s >= 1.0:
            if self.fault == "missing":
                del out["gear"]
            if self.fault == "foreign":
                out["ratio"] = 1.0
            if self.fault == "fraction":
                out["gear"] = 2.5
            if self.fault == "range":
                out["gear"] = 7
            if self.fault == "dataclass":
                return Commands(engine_torque_n_m=10.0, brake_torque_n_m=0.0)
        return out


@pytest.mark.parametrize(
    "fault, pattern",
    [
        ("missing", r"missing command 'gear' \(architecture 'cx5_at'|missing command 'gear'"),
        ("foreign", r"architecture 'conventional_at' takes no command 'ratio'"),
        ("fraction", r"gear = 2\.5 is not a whole number"),
        ("range", r"gear = 7 is outside its range \[1, 6\]"),
        ("dataclass", r"missing command 'gear' \(architecture 'conventional_at' requires"),
    ],
)
def test_bad_gear_commands_are_refused_with_the_signal_and_the_time(short_cycle, fault, pattern):
    with pytest.raises(ControllerError, match=r"'gear rule' at t = 1\.0\d\d s: " + pattern):
        hevsim.simulate(VEHICLE, short_cycle, CONFIG, controller=Faulty(fault))


def test_the_plant_fmu_of_the_automatic_has_its_gear_commands(tmp_path, short_cycle, cx5):
    """Exported with the automatic, the FMU's inputs are the gear commands and its outputs
    the gearbox's sensors; driven through FMPy with the rule it matches the plant stepped
    directly (same pauses, same compiled code)."""
    from fmpy import read_model_description

    from hevsim.cosim.fmi import export_plant_fmu
    from test_fmi import PlantSession

    commands, sensors = plant_signals(cx5)
    assert commands == ("engine_torque_n_m", "gear", "lockup", "brake_torque_n_m", "fuel_on")
    path = export_plant_fmu(tmp_path / "cx5.fmu", cx5, short_cycle)
    md = read_model_description(str(path), validate=True)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert inputs == list(commands)
    assert {"gear_measured", "shifting", "turbine_speed_rad_s", "lockup_engagement"} <= outputs
    assert "ratio_measured" not in outputs and "soc" not in outputs
    session = PlantSession(path)
    assert session.sensor_names == list(sensors)
    plant = PlantStepper(cx5, short_cycle, CONFIG)
    rule, twin = GearRule(), GearRule()
    rule.reset(cx5, short_cycle)
    twin.reset(cx5, short_cycle)
    h = 0.008
    try:
        for i in range(round(20.0 / h)):
            s = session.sensors()
            session.set({k: float(v) for k, v in rule.step(s).items()})
            session.fmu.doStep(i * h, h)
            plant.advance(twin.step(plant.sensors), h)
        fuel, gear, v = session.get("fuel_mass_kg", "gear_measured", "vehicle_speed_m_s")
    finally:
        session.close()
    assert gear == plant.sensors.gear >= 2.0  # it shifted on the way to 50 km/h
    assert v == plant.sensors.vehicle_speed_m_s > 3.0
    assert fuel == plant.outputs()["fuel_mass_kg"] > 0.0


class MotorRule:
    """A battery-electric car's controller: the motor gives the driver's wheel torque through
    the reduction (and regenerates what the brake pedal asks, within its limits)."""

    name = "motor rule"
    period_s = 0.008

    def reset(self, vehicle, cycle):
        self.k = vehicle.reduction.ratio

    def step(self, s):
        if s.brake_pedal > 0.0:
            motor = max(-s.brake_torque_demand_n_m / self.k, s.motor_torque_min_n_m)
            return {
                "motor_torque_n_m": motor,
                "brake_torque_n_m": s.brake_torque_demand_n_m + motor * self.k,
            }
        torque = min(s.wheel_torque_demand_n_m / self.k, s.motor_torque_max_n_m)
        return {"motor_torque_n_m": torque, "brake_torque_n_m": 0.0}


def test_a_battery_electric_car_takes_motor_and_brake_commands(short_cycle):
    result = hevsim.simulate("bev", short_cycle, CONFIG, controller=MotorRule())
    s = result.summary
    assert s["speed_error_peak_km_h"] < s["trace_tolerance_km_h"]
    assert s["regenerated_kwh"] > 0.0
    with pytest.raises(ControllerError, match="architecture 'bev' takes no command 'gear'"):

        class WithGear(MotorRule):
            def step(self, s):
                return {**super().step(s), "gear": 1}

        hevsim.simulate("bev", short_cycle, CONFIG, controller=WithGear())
