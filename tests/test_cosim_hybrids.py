"""A user's controller on the three hybrids of issue 14 — the P2 (``p2_at``, vehicle
``explorer_hev``), the power-split (``power_split``, ``prius``) and the series hybrid
(``series``, ``note_epower``): each architecture's own commands (what its SCU writes) and
sensors, a Python controller that gives the built-in strategy's commands from outside, a
controller that leaves out a required command, and the plant FMU of one of them."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.cosim import Commands, ControllerError
from hevsim.cosim.fmi import plant_signals
from hevsim.cycles import DriveCycle
from hevsim.sim.controller import BOOL_COMMANDS

CONFIG = hevsim.SimulationConfig(soc_correction="none", on_trace_miss="ignore")
#: the first 300 s of FTP-75 (its first four hills)
FIRST_S = 300.0

#: vehicle -> (its commands in order, the sensors of its own it must offer)
HYBRIDS = {
    "explorer_hev": (
        (
            "engine_torque_n_m",
            "motor_torque_n_m",
            "k0",
            "gear",
            "lockup",
            "brake_torque_n_m",
            "fuel_on",
            "engine_on",
        ),
        {
            "engine_speed_rad_s",
            "motor_speed_rad_s",
            "k0_engagement",
            "k0_locked",
            "gear",
            "soc",
            "battery_discharge_limit_w",
            "battery_charge_limit_w",
        },
    ),
    "prius": (
        (
            "engine_torque_n_m",
            "engine_speed_target_rad_s",
            "ring_torque_n_m",
            "brake_torque_n_m",
            "fuel_on",
            "engine_on",
        ),
        {
            "engine_speed_rad_s",
            "mg1_speed_rad_s",
            "motor_speed_rad_s",
            "soc",
            "battery_discharge_limit_w",
            "battery_charge_limit_w",
        },
    ),
    "note_epower": (
        (
            "engine_on",
            "fuel_on",
            "engine_torque_n_m",
            "engine_speed_target_rad_s",
            "motor_torque_n_m",
            "brake_torque_n_m",
        ),
        {
            "engine_speed_rad_s",
            "motor_speed_rad_s",
            "soc",
            "battery_discharge_limit_w",
            "battery_charge_limit_w",
        },
    ),
}


@pytest.fixture(scope="module")
def ftp75_start() -> DriveCycle:
    ftp = hevsim.load_cycle("ftp75")
    keep = ftp.time_s <= FIRST_S
    return DriveCycle(
        time_s=ftp.time_s[keep],
        speed_m_s=ftp.speed_m_s[keep],
        name="ftp75_300s",
        source=f"the first {FIRST_S:g} s of FTP-75",
    )


class Mirror:
    """A controller from outside that gives, at each tick, the commands the built-in SCU
    would: the compiled SCU step runs on a request array of the controller's own (its memory
    in the run's controller states, as the built-in's), and only the architecture's commands
    reach the plant — what the local controllers read beside them must come from the
    commands or the architecture's bus, or the run departs from the built-in one."""

    name = "mirror"
    period_s = 0.008

    def __init__(self, leave_out: str | None = None) -> None:
        self.leave_out = leave_out
        self.seen = []
        self.clipped = 0

    def bind(self, run):
        self.run = run
        self.r = run.arrays.r.copy()

    def reset(self, vehicle, cycle):
        pass

    def step(self, s):
        self.seen.append(s)
        run = self.run
        a, packed = run.arrays, run.run
        acc, brk = run.pedals
        packed.kernels.supervisor_step(
            self.r, a.cs, run.x, acc, brk, packed.p, packed.tab, run.grade_rad, self.period_s,
            a.status,
        )  # fmt: skip
        limits = run.request_limits()
        out = {}
        for name, slot in run.control.commands:
            value = float(self.r[slot])
            if name in ("fuel_on", "engine_on"):
                out[name] = value > 0.5
                continue
            lo, hi = limits[name]
            # the step interface refuses what the MCU would clip: the P2's built-in SCU asks
            # up to 855 N m of its 240 N m machine while it cranks through K0 (150 ticks on
            # these 300 s), its MCU clips to the envelope; clipped here first, the same run
            if not lo <= value <= hi:
                self.clipped += 1
                value = min(max(value, lo), hi)
            out[name] = value
        if self.leave_out is not None and s.time_s >= 1.0:
            del out[self.leave_out]
        return out


@pytest.mark.parametrize("vehicle", sorted(HYBRIDS))
def test_the_hybrids_offer_their_own_commands_and_sensors(vehicle):
    commands, own = HYBRIDS[vehicle]
    v = hevsim.load_vehicle(vehicle)
    got_commands, sensors = plant_signals(v)
    assert got_commands == commands
    assert own <= set(sensors)


#: the summary figure that counts engine starts
STARTS = {"explorer_hev": "engine_starts", "prius": "engine_starts", "note_epower": "genset_starts"}


@pytest.mark.parametrize("vehicle", sorted(HYBRIDS))
def test_a_controller_from_outside_drives_each_hybrid_as_its_builtin_strategy(vehicle, ftp75_start):
    """The mirror follows the cycle within the driver's tolerance and burns the built-in
    run's fuel, ends at its SOC and starts the engine as often. Its commands are the built-in
    SCU's and the local controllers read only the commands and what the architecture's bus
    recomputes from the same state (the P2's TCU: the converter's torques), so the two runs
    are the same compiled arithmetic: equal to rounding (1e-9 relative). A slot the local
    controllers read that were neither a command nor on the bus would keep its initial value
    in the plant's requests (the mirror's SCU writes its own array) and the runs would part
    by far more (an engine that never starts, a gear never left)."""
    builtin = hevsim.simulate(vehicle, ftp75_start, CONFIG)
    mirror = Mirror()
    own = hevsim.simulate(vehicle, ftp75_start, CONFIG, controller=mirror)
    s, b = own.summary, builtin.summary
    assert s["speed_error_peak_km_h"] < s["trace_tolerance_km_h"]
    assert abs(s["audit_residual_fraction"]) < 1e-5
    assert s["fuel_kg"] > 0.0
    assert s["fuel_kg"] == pytest.approx(b["fuel_kg"], rel=1e-9)
    assert s["soc_final"] == pytest.approx(b["soc_final"], rel=1e-9)
    starts = STARTS[vehicle]
    assert s[starts] == b[starts] >= 1.0
    # the sensors it read were the plant's: SOC within the battery's window, limits > 0
    socs = np.array([x.soc for x in mirror.seen])
    assert np.all((socs > 0.2) & (socs < 0.95))
    assert all(x.battery_discharge_limit_w > 0.0 for x in mirror.seen)
    assert all(not math.isnan(x.motor_speed_rad_s) for x in mirror.seen)
    assert math.isnan(mirror.seen[0].ratio)  # not offered by a hybrid without an IVT


#: per vehicle: a required command to leave out
REQUIRED = {
    "explorer_hev": "motor_torque_n_m",
    "prius": "ring_torque_n_m",
    "note_epower": "engine_on",
}


@pytest.mark.parametrize("vehicle", sorted(REQUIRED))
def test_a_controller_that_leaves_out_a_required_command_is_refused(vehicle, short_cycle):
    left_out = REQUIRED[vehicle]
    arch = hevsim.load_vehicle(vehicle).architecture_name
    with pytest.raises(
        ControllerError,
        match=rf"'mirror' at t = 1\.0\d\d s: missing command '{left_out}' "
        rf"\(architecture '{arch}' requires ",
    ):
        hevsim.simulate(vehicle, short_cycle, CONFIG, controller=Mirror(leave_out=left_out))


@pytest.mark.parametrize("vehicle", sorted(HYBRIDS))
def test_the_ivt_commands_are_refused_on_the_hybrids(vehicle, short_cycle):
    arch = hevsim.load_vehicle(vehicle).architecture_name

    class IvtController:
        name, period_s = "ivt", 0.008

        def reset(self, vehicle, cycle): ...

        def step(self, s):
            return Commands(engine_torque_n_m=0.0, ratio=0.0, brake_torque_n_m=0.0)

    with pytest.raises(ControllerError, match=rf"architecture '{arch}' takes no command 'ratio'"):
        hevsim.simulate(vehicle, short_cycle, CONFIG, controller=IvtController())


class SeriesRule:
    """A rule of one's own for the series hybrid: the genset started at 5 s (the generator
    cranks it to 2400 rpm, then holds that speed while the engine gives 40 N m); the motor
    gives the driver's wheel torque and regenerates what the brake pedal asks."""

    name = "series rule"
    period_s = 0.008

    def reset(self, vehicle, cycle):
        self.k = vehicle.reduction.ratio
        self.on = False

    def step(self, s):
        self.on = s.time_s >= 5.0
        if s.brake_pedal > 0.0:
            motor = max(-s.brake_torque_demand_n_m / self.k, s.motor_torque_min_n_m)
            brake = s.brake_torque_demand_n_m + motor * self.k
        else:
            motor = min(s.wheel_torque_demand_n_m / self.k, s.motor_torque_max_n_m)
            brake = 0.0
        running = self.on and s.engine_speed_rad_s > 100.0
        return {
            "engine_on": self.on,
            "fuel_on": running,
            "engine_torque_n_m": 40.0 if running else 0.0,
            "engine_speed_target_rad_s": 2400.0 * math.pi / 30.0 if self.on else 0.0,
            "motor_torque_n_m": motor,
            "brake_torque_n_m": max(brake, 0.0),
        }


def test_the_plant_fmu_of_the_series_hybrid_has_its_genset_commands(tmp_path, short_cycle):
    """Exported with the series hybrid, the FMU's inputs are its genset and motor commands and
    its outputs its sensors; driven through FMPy by a rule of one's own it matches the plant
    stepped directly (same pauses, same compiled code)."""
    from fmpy import read_model_description

    from hevsim.cosim.fmi import PlantStepper, export_plant_fmu
    from test_fmi import PlantSession

    note = hevsim.load_vehicle("note_epower")
    commands, sensors = plant_signals(note)
    path = export_plant_fmu(tmp_path / "note.fmu", note, short_cycle)
    md = read_model_description(str(path), validate=True)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name: v for v in md.modelVariables if v.causality == "output"}
    assert inputs == list(commands)
    assert {"engine_speed_rad_s", "battery_charge_limit_w", "motor_torque_max_n_m"} <= set(outputs)
    assert outputs["battery_discharge_limit_w"].unit == "W"
    session = PlantSession(path)
    assert session.sensor_names == list(sensors)
    plant = PlantStepper(note, short_cycle, CONFIG)
    rule, twin = SeriesRule(), SeriesRule()
    rule.reset(note, short_cycle)
    twin.reset(note, short_cycle)
    h = 0.008
    try:
        for i in range(round(20.0 / h)):
            s = session.sensors()
            out = rule.step(s)
            bools = [k for k in out if k in BOOL_COMMANDS]
            session.fmu.setBoolean([session.vr[k] for k in bools], [bool(out[k]) for k in bools])
            session.set({k: float(v) for k, v in out.items() if k not in bools})
            session.fmu.doStep(i * h, h)
            plant.advance(twin.step(plant.sensors), h)
        soc, v, w = session.get("soc", "vehicle_speed_m_s", "engine_speed_rad_s")
    finally:
        session.close()
    assert v == plant.sensors.vehicle_speed_m_s > 3.0
    assert soc == plant.sensors.soc
    assert w == plant.sensors.engine_speed_rad_s
    assert w == pytest.approx(2400.0 * math.pi / 30.0, rel=0.05)  # the generator holds it
