"""Ambient (air density, full load, cycle-file columns), battery temperature and cabin climate
(issue 17): hand calculations, the source data, and runs that show each effect."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hevsim
from hevsim.components.battery_kernels import battery_power_limits
from hevsim.components.battery_thermal import LI_ION, NIMH
from hevsim.components.body_kernels import road_load_forces
from hevsim.components.cabin import CabinParams
from hevsim.core import layout as L
from hevsim.core.ambient import (
    REFERENCE_PRESSURE_PA,
    REFERENCE_TEMP_K,
    air_density_ratio,
    climate_power_w,
    full_load_factor,
)
from hevsim.cycles import DriveCycle, load_cycle
from hevsim.cycles.csvfile import parse_cycle_csv
from hevsim.errors import CycleFileError, HevsimError
from hevsim.reports.run_plots import plot_run
from hevsim.sim.config import Ambient, SimulationConfig
from hevsim.sim.pack import pack
from hevsim.vehicles import load_vehicle
from test_paper_unchanged import PINNED

#: baseline FTP-75 fuel [kg] at the default ambient: tests/test_paper_unchanged.py's pin, exactly
#: (bit-identical to the build before the ambient became an input; it moves only with that pin)
BASELINE_FTP75_FUEL_KG = PINNED["baseline/ftp75"]["fuel_kg"]
#: ISA standard atmosphere at 1600 m [kPa]: 101.325 (1 - 2.25577e-5 h)^5.25588
P_1600M_KPA = 101.325 * (1.0 - 2.25577e-5 * 1600.0) ** 5.25588
R_AIR = 287.05  # [J/(kg K)]


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


def _launch_cycle(seconds: float = 120.0) -> DriveCycle:
    """Stop-and-go: 0 -> 60 km/h -> 0 every 40 s."""
    t = np.arange(0.0, seconds + 1.0, 1.0)
    phase = np.mod(t, 40.0)
    v_km_h = np.where(phase < 15, 4.0 * phase, np.where(phase < 30, 60.0 - 4.0 * (phase - 15), 0))
    return DriveCycle(t, np.clip(v_km_h, 0.0, None) / 3.6, name="launches")


# --- ambient ---------------------------------------------------------------------------------


def test_the_default_ambient_is_the_reference_exactly():
    default = Ambient()
    assert default.temperature_k == REFERENCE_TEMP_K
    assert default.pressure_pa == REFERENCE_PRESSURE_PA
    assert air_density_ratio(default.temperature_k, default.pressure_pa) == 1.0
    run = pack(load_vehicle("baseline"), load_cycle("udds"), SimulationConfig())
    assert full_load_factor(run.p, default.temperature_k, default.pressure_pa) == 1.0
    assert run.p[L.P_AIR_DENSITY_RATIO] == 1.0 and run.p[L.P_FULL_LOAD_FACTOR] == 1.0


def test_default_ambient_leaves_the_baseline_ftp75_bit_identical():
    implicit = _quiet(hevsim.simulate, "baseline", "ftp75")
    explicit = _quiet(hevsim.simulate, "baseline", "ftp75", ambient=Ambient())
    assert implicit.summary["fuel_kg"] == BASELINE_FTP75_FUEL_KG
    assert explicit.summary["fuel_kg"] == BASELINE_FTP75_FUEL_KG
    # and the ambient does act: half a kelvin warmer is thinner air, less drag, less fuel
    warmer = _quiet(hevsim.simulate, "baseline", "ftp75", ambient=20.5)
    assert warmer.summary["fuel_kg"] < BASELINE_FTP75_FUEL_KG


def test_air_density_at_1600_m_and_35_c_lowers_the_drag_as_rho_says():
    t_k, p_pa = 35.0 + 273.15, P_1600M_KPA * 1e3
    ratio = air_density_ratio(t_k, p_pa)
    rho_ref = REFERENCE_PRESSURE_PA / (R_AIR * REFERENCE_TEMP_K)
    assert_allclose(ratio, p_pa / (R_AIR * t_k) / rho_ref, rtol=1e-12)
    assert_allclose(ratio, 0.7838, atol=5e-4)  # 83.5 kPa / 101.3 kPa x 293 K / 308 K
    vehicle = load_vehicle("baseline")
    run = pack(vehicle, load_cycle("hwfet"), SimulationConfig())
    _, f_ref, _ = road_load_forces(run.p, 25.0, 0.0, 1.0, 1.0)
    _, f_alt, _ = road_load_forces(run.p, 25.0, 0.0, 1.0, ratio)
    body = vehicle.body
    assert_allclose(
        f_ref, 0.5 * body.air_density_kg_m3 * body.drag_coefficient * body.frontal_area_m2 * 625
    )
    assert_allclose(f_alt / f_ref, ratio, rtol=1e-12)
    # a whole run: the audit's aerodynamic energy scales with the density (same trace)
    ref = _quiet(hevsim.simulate, "baseline", "hwfet")
    alt = _quiet(
        hevsim.simulate,
        "baseline",
        "hwfet",
        ambient={"temperature_c": 35.0, "pressure_kpa": P_1600M_KPA},
    )
    assert_allclose(alt.audit["aero_j"] / ref.audit["aero_j"], ratio, rtol=0.01)
    assert alt.summary["fuel_kg"] < ref.summary["fuel_kg"]


def test_full_load_factor_iso_1585_and_the_turbocharged_engine():
    t_k, p_pa = 35.0 + 273.15, P_1600M_KPA * 1e3
    na = pack(load_vehicle("baseline"), load_cycle("udds"), SimulationConfig()).p
    expected = (p_pa / REFERENCE_PRESSURE_PA) ** 1.2 * (REFERENCE_TEMP_K / t_k) ** 0.6
    assert_allclose(full_load_factor(na, t_k, p_pa), expected, rtol=1e-12)
    assert_allclose(expected, 0.7697, atol=5e-4)  # 0.7928 for the pressure x 0.9705
    turbo_vehicle = load_vehicle("cla250_dct")
    assert turbo_vehicle.engine.boost_pressure_ratio > 1.0
    turbo = pack(turbo_vehicle, load_cycle("udds"), SimulationConfig()).p
    # the wastegate holds the boost: only the intake temperature counts
    assert_allclose(full_load_factor(turbo, t_k, p_pa), (REFERENCE_TEMP_K / t_k) ** 0.6)
    # packed at the run's start ambient for the supervisors
    cold = pack(
        load_vehicle("baseline"),
        load_cycle("udds"),
        SimulationConfig(ambient={"temperature_c": -7.0}),
    )
    assert_allclose(cold.p[L.P_FULL_LOAD_FACTOR], (REFERENCE_TEMP_K / 266.15) ** 0.6)


# --- cycle-file ambient ---------------------------------------------------------------------


def _csv(columns: str, rows) -> str:
    return columns + "\n" + "\n".join(",".join(str(v) for v in row) for row in rows) + "\n"


def test_cycle_ambient_columns_parse_in_their_units():
    text = _csv(
        "time_s,speed_km_h,ambient_temperature_k,pressure [hPa]",
        [(0, 0, 300.15, 900), (1, 5, 301.15, 899)],
    )
    cycle = parse_cycle_csv(text, "amb.csv")
    assert_allclose(cycle.ambient_temperature_c, [27.0, 28.0])
    assert_allclose(cycle.ambient_pressure_kpa, [90.0, 89.9])
    resampled = cycle.resampled(0.5)
    assert_allclose(resampled.ambient_temperature_c, [27.0, 27.5, 28.0])


def test_a_constant_cycle_column_is_the_run_ambient_and_a_varying_one_is_followed():
    base = _launch_cycle(80.0)
    n = base.time_s.size
    constant = DriveCycle(
        base.time_s, base.speed_m_s, name="c", ambient_temperature_c=np.full(n, 35.0)
    )
    by_config = _quiet(hevsim.simulate, "baseline", base, ambient=35.0)
    by_cycle = _quiet(hevsim.simulate, "baseline", constant)
    assert by_cycle.summary["fuel_kg"] == by_config.summary["fuel_kg"]
    ramp_c = np.linspace(-10.0, 40.0, n)
    varying = DriveCycle(base.time_s, base.speed_m_s, name="v", ambient_temperature_c=ramp_c)
    run = pack(load_vehicle("baseline"), varying, SimulationConfig())
    assert run.p[L.P_AMBIENT_VARIES] == 1.0 and run.p[L.P_AMBIENT_TEMP_K] == -10.0 + 273.15
    res = _quiet(hevsim.simulate, "baseline", varying)
    df = res.to_dataframe()
    assert_allclose(
        df["ambient_temperature_c"],
        np.interp(df["time_s"], base.time_s, ramp_c),
        atol=1e-9,
    )
    shown = dict((label, value) for label, value, _ in res.summary_rows())
    assert shown["ambient"].startswith(f"{min(ramp_c):g} to {max(ramp_c):g} °C (cycle file)")
    # the drag followed: the varying run's lies between those of the -10 °C and 40 °C runs, and
    # so does its fuel (hot air costs full load: the operating line, planned on the reference
    # map, runs the engine faster; thinner air costs less drag)
    cold = _quiet(hevsim.simulate, "baseline", base, ambient=-10.0)
    hot = _quiet(hevsim.simulate, "baseline", base, ambient=40.0)
    assert hot.audit["aero_j"] < res.audit["aero_j"] < cold.audit["aero_j"]
    fuels = sorted((cold.summary["fuel_kg"], hot.summary["fuel_kg"]))
    assert fuels[0] < res.summary["fuel_kg"] < fuels[1]


@pytest.mark.parametrize(
    ("columns", "rows", "message"),
    [
        (
            "time_s,speed_km_h,temperature_f",
            [(0, 0, 68), (1, 3, 68)],
            "1: column 'temperature_f': expected an ambient temperature unit",
        ),
        ("time_s,speed_km_h,temperature", [(0, 0, 20), (1, 3, 20)], "got no unit"),
        (
            "time_s,speed_km_h,temperature_k",
            [(0, 0, 293), (1, 3, 20)],
            "3: column 'temperature_k': expected an ambient temperature from -40 to 55 °C, "
            "got 20 (= -253.15 °C)",
        ),
        (
            "time_s,speed_km_h,temperature_c",
            [(0, 0, 20), (1, 3, 80)],
            "3: column 'temperature_c': expected an ambient temperature from -40 to 55 °C, got 80",
        ),
        (
            "time_s,speed_km_h,pressure_kpa",
            [(0, 0, 101), (1, 3, "high")],
            "3: column 'pressure_kpa': expected a number, got 'high'",
        ),
        (
            "time_s,speed_km_h,pressure_pa",
            [(0, 0, 101), (1, 3, 101)],
            "2: column 'pressure_pa': expected an ambient pressure from 50 to 110 kPa, "
            "got 101 (= 0.101 kPa)",
        ),
        (
            "time_s,speed_km_h,pressure_psi",
            [(0, 0, 14.7), (1, 3, 14.7)],
            "expected an ambient pressure unit",
        ),
    ],
)
def test_bad_ambient_columns_name_the_file_line_and_column(columns, rows, message):
    with pytest.raises(CycleFileError) as err:
        parse_cycle_csv(_csv(columns, rows), "amb.csv")
    assert str(err.value).startswith("amb.csv:")
    assert message in str(err.value)


def test_a_drive_cycle_refuses_an_ambient_out_of_range():
    with pytest.raises(
        ValueError,
        match=r"ambient_temperature_c\[1\] = 99.0, expected an ambient temperature from -40 to 55",
    ):
        DriveCycle([0.0, 1.0], [0.0, 1.0], ambient_temperature_c=[20.0, 99.0])
    with pytest.raises(ValueError, match="ambient_pressure_kpa has 1 points, expected 2"):
        DriveCycle([0.0, 1.0], [0.0, 1.0], ambient_pressure_kpa=[100.0])


def test_a_distance_column_keys_the_ambient_on_the_distance_driven():
    text = _csv(
        "time_s,speed_km_h,distance_km,temperature_c,pressure_kpa",
        [
            (0, 0, 12.0, 10, 100),  # an odometer: counted from the first row
            (1, 0, 12.0, 11, 100),  # a stop: its last row holds
            (2, 36, 12.01, 12, 99),
            (3, 36, 12.02, 14, 98),
            (4, 0, 12.02, 15, 98),  # stopped again: the last row of the stop
            (5, 0, 12.02, 16, 97),
        ],
    )
    cycle = parse_cycle_csv(text, "route.csv")
    assert cycle.ambient_key == "distance"
    assert_allclose(cycle.ambient_distance_m, [0.0, 10.0, 20.0])
    assert_allclose(cycle.ambient_temperature_c, [11.0, 12.0, 16.0])
    assert_allclose(cycle.ambient_pressure_kpa, [100.0, 99.0, 97.0])
    # the time grid does not move a distance-keyed ambient
    resampled = cycle.resampled(0.5)
    assert resampled.ambient_key == "distance"
    assert_allclose(resampled.ambient_temperature_c, cycle.ambient_temperature_c)
    # without an ambient column a distance column is ignored, like any other
    plain = parse_cycle_csv(_csv("time_s,speed_km_h,distance_ft", [(0, 0, 0), (1, 3, 4)]), "p.csv")
    assert plain.ambient_key is None and plain.ambient_distance_m is None


@pytest.mark.parametrize(
    ("rows", "columns", "message"),
    [
        (
            [(0, 0, 0, 20), (1, 5, 2, 20), (2, 5, 1, 20)],
            "time_s,speed_km_h,distance_m,temperature_c",
            "4: column 'distance_m': expected a distance >= 2 (the distance driven does not "
            "decrease), got 1",
        ),
        (
            [(0, 0, 0, 20), (1, 5, 0, 21)],
            "time_s,speed_km_h,distance_m,temperature_c",
            "3: column 'distance_m': expected the distance to grow along the file",
        ),
        (
            [(0, 0, 0, 20), (1, 5, 1, 21)],
            "time_s,speed_km_h,distance_ft,temperature_c",
            "1: column 'distance_ft': expected a distance unit",
        ),
        (
            [(0, 0, 0, 20), (1, 5, "far", 21)],
            "time_s,speed_km_h,distance_m,temperature_c",
            "3: column 'distance_m': expected a number, got 'far'",
        ),
    ],
)
def test_bad_distance_columns_name_the_file_line_and_column(rows, columns, message):
    with pytest.raises(CycleFileError) as err:
        parse_cycle_csv(_csv(columns, rows), "route.csv")
    assert str(err.value).startswith("route.csv:")
    assert message in str(err.value)


def test_a_drive_cycle_refuses_a_bad_distance_key():
    t, v = [0.0, 1.0, 2.0], [0.0, 1.0, 2.0]
    with pytest.raises(ValueError, match="ambient_distance_m is given without an ambient"):
        DriveCycle(t, v, ambient_distance_m=[0.0, 5.0])
    with pytest.raises(ValueError, match=r"ambient_distance_m\[0\] = 1.0, expected 0 m"):
        DriveCycle(t, v, ambient_distance_m=[1.0, 5.0], ambient_temperature_c=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"\[2\] = 5.0, expected a distance greater than 5 m"):
        DriveCycle(t, v, ambient_distance_m=[0.0, 5.0, 5.0], ambient_temperature_c=[0, 1, 2])
    with pytest.raises(
        ValueError, match="ambient_pressure_kpa has 3 points, expected 2 .one per ambient_distance"
    ):
        DriveCycle(t, v, ambient_distance_m=[0.0, 5.0], ambient_pressure_kpa=[90, 91, 92])
    with pytest.raises(ValueError, match="with_ambient needs temperature_c or pressure_kpa"):
        DriveCycle(t, v).with_ambient(distance_m=[0.0, 1.0])


def test_a_distance_keyed_ambient_follows_the_car_not_the_clock(tmp_path):
    base = load_cycle("udds")
    route_m = np.array([0.0, 2000.0, 6000.0, 12_000.0])
    pressure_kpa = np.array([101.0, 95.0, 80.0, 80.0])  # up a pass, then on its plateau
    temperature_c = np.array([20.0, 15.0, 5.0, 5.0])
    cycle = base.with_ambient(
        temperature_c=temperature_c, pressure_kpa=pressure_kpa, distance_m=route_m
    )
    run = pack(load_vehicle("baseline"), cycle, SimulationConfig())
    assert run.p[L.P_AMBIENT_VARIES] == 2.0
    res = _quiet(hevsim.simulate, "baseline", cycle)
    df = res.to_dataframe()
    # each interval's ambient is the route's at the distance the car had driven at its start
    for channel, given in (("ambient_temperature_c", temperature_c),):
        assert_allclose(df[channel], np.interp(df["distance_m"], route_m, given), atol=1e-6)
    # keyed on time the same values would land elsewhere along the trace: not the same run
    on_time = base.with_ambient(
        temperature_c=np.interp(base.time_s, route_m / route_m[-1] * base.duration_s, temperature_c)
    )
    by_time = _quiet(hevsim.simulate, "baseline", on_time)
    assert not np.allclose(
        by_time.to_dataframe()["ambient_temperature_c"], df["ambient_temperature_c"]
    )
    # thin air on the plateau: less drag than at sea level over the same trace
    flat = _quiet(hevsim.simulate, "baseline", base)
    assert res.audit["aero_j"] < flat.audit["aero_j"]
    shown = dict((label, value) for label, value, _ in res.summary_rows())
    assert shown["ambient"] == (
        "5 to 20 °C (cycle file, along distance), 80 to 101 kPa (cycle file, along distance)"
    )
    # saved and loaded: the cycle keeps its ambient and its key
    loaded = hevsim.load_result(res.save(tmp_path / "pass.hevsim"))
    assert loaded.cycle.ambient_key == "distance"
    assert_allclose(loaded.cycle.ambient_distance_m, route_m)
    assert_allclose(loaded.cycle.ambient_pressure_kpa, pressure_kpa)
    assert dict((k, v) for k, v, _ in loaded.summary_rows())["ambient"] == shown["ambient"]


def test_an_unevenly_spaced_distance_key_is_resampled_on_its_closest_spacing():
    base = _launch_cycle(80.0)
    route_m = np.array([0.0, 50.0, 75.0, 400.0])
    cycle = base.with_ambient(temperature_c=[0.0, 10.0, 30.0, 30.0], distance_m=route_m)
    run = pack(load_vehicle("baseline"), cycle, SimulationConfig())
    assert_allclose(run.p[L.P_AMBIENT_INV_DX], 1.0 / 25.0)
    res = _quiet(hevsim.simulate, "baseline", cycle)
    df = res.to_dataframe()
    assert_allclose(
        df["ambient_temperature_c"],
        np.interp(df["distance_m"], route_m, [0.0, 10.0, 30.0, 30.0]),
        atol=1e-6,
    )


# --- battery temperature -------------------------------------------------------------------


def test_nimh_resistance_factor_from_advisor_data():
    # ESS_NiMH7_rc_temp ess_rt at SOC 0.6: 0.01951 ohm at 1 °C, 0.00925 at 26 °C, 0.007362 at
    # 40 °C; hevsim takes the mean over SOC 0.4-0.8, within 4 % of these
    assert_allclose(NIMH.resistance_ratio[1], 0.00925 / 0.01951, rtol=0.04)
    assert_allclose(NIMH.resistance_ratio[2], 0.007362 / 0.01951, rtol=0.04)
    assert NIMH.resistance_factor(25.0) == 1.0
    # exact on the data points (relative to the 25 °C reference)
    f1, f26 = NIMH.resistance_factor(np.array([1.0, 26.0]))
    assert_allclose(f1 / f26, 1.0 / NIMH.resistance_ratio[1], rtol=1e-12)
    # -7 °C: the 1-26 °C Arrhenius law extended (E_a about 20 kJ/mol)
    assert_allclose(NIMH.activation_energy_j_mol(0), 19.5e3, rtol=0.01)  # ln(2.045) R / 3.05e-4 K
    assert_allclose(NIMH.resistance_factor(-7.0), 2.576, atol=0.01)
    assert_allclose(LI_ION.resistance_factor(-7.0), 3.94, atol=0.02)  # Saft, E_a about 28 kJ/mol
    assert LI_ION.resistance_factor(25.0) == 1.0


def test_cold_cells_lower_the_power_limits():
    cold = pack(
        load_vehicle("hev"), load_cycle("udds"), SimulationConfig(initial_temperature_c=-7.0)
    )
    p, tab = cold.p, cold.tab
    warm_dis, warm_chg = battery_power_limits(p, tab, 0.6, 298.15)
    cold_dis, cold_chg = battery_power_limits(p, tab, 0.6, 266.15)
    # the voltage window binds: I = (V_oc - V_min) / (R f), P = V_min I
    assert_allclose(cold_dis / warm_dis, 1.0 / NIMH.resistance_factor(-7.0), rtol=0.02)
    assert cold_chg < 0.45 * warm_chg
    assert_allclose(cold_dis, 4278.0, rtol=0.01)
    # a warm start holds the cells at the reference: factor 1 whatever the state says
    warm = pack(load_vehicle("hev"), load_cycle("udds"), SimulationConfig())
    assert warm.x0[L.X_BATTERY_TEMP_K] == 298.15
    assert battery_power_limits(warm.p, warm.tab, 0.6, 266.15) == (warm_dis, warm_chg)


def test_the_battery_heats_up_under_load_and_its_heat_is_audited():
    res = _quiet(hevsim.simulate, "hev", _launch_cycle(200.0), initial_temperature=25.0)
    df = res.to_dataframe()
    temp_k = df["battery_temperature_c"].to_numpy() + 273.15
    assert temp_k[0] == 298.15 and temp_k[-1] > temp_k[0] + 0.5
    audit = res.audit
    mass_kg = load_vehicle("hev").battery.mass_kg
    stored_j = mass_kg * NIMH.specific_heat_j_kg_k * (temp_k[-1] - temp_k[0])
    assert_allclose(audit["battery_heat_stored_j"], stored_j, rtol=1e-3)
    assert 0.0 < audit["battery_heat_stored_j"] < audit["battery_loss_j"]
    assert_allclose(
        audit["battery_heat_to_air_j"] + audit["battery_heat_stored_j"], audit["battery_loss_j"]
    )
    assert abs(audit["residual_fraction"]) < 1e-3


# --- cabin climate -------------------------------------------------------------------------


def _cabin_p(cabin: CabinParams, vehicle: str = "hev"):
    v = load_vehicle(vehicle).model_copy(update={"cabin": cabin})
    return pack(v, load_cycle("udds"), SimulationConfig()).p


def test_cabin_load_at_35_c_with_sun_and_at_minus_7_c():
    sc03 = CabinParams(climate_control=True, solar_irradiance_w_m2=850.0)
    p = _cabin_p(sc03)
    gain_w = 65.0 * (35.0 - 22.0) + 850.0 * 2.0 * 0.5  # 845 W through the shell, 850 W of sun
    assert_allclose(sc03.heat_gain_w(35.0), gain_w)
    assert_allclose(climate_power_w(p, 308.15), 150.0 + gain_w / 2.5)  # 828 W
    # -7 °C: the heater core takes 1885 W from the coolant (engine thermal); only the blower
    assert_allclose(sc03.heat_gain_w(-7.0), -65.0 * 29.0 + 850.0)
    assert_allclose(climate_power_w(_cabin_p(CabinParams(climate_control=True)), 266.15), 150.0)
    # the BEV heats electrically: PTC at COP 1, or a heat pump
    bev_p = _cabin_p(CabinParams(climate_control=True), "bev")
    assert_allclose(climate_power_w(bev_p, 266.15), 150.0 + 65.0 * 29.0)
    pump_p = _cabin_p(CabinParams(climate_control=True, heater_cop=2.5), "bev")
    assert_allclose(climate_power_w(pump_p, 266.15), 150.0 + 65.0 * 29.0 / 2.5)
    # off by default: nothing at any ambient, and the heater core sees no demand
    off = _cabin_p(CabinParams())
    assert climate_power_w(off, 266.15) == 0.0 and off[L.P_CABIN_CONDUCTANCE_W_K] == 0.0


def test_climate_power_is_drawn_on_the_path_the_vehicle_has():
    cycle = _launch_cycle(80.0)
    on = {"cabin": {"climate_control": True, "solar_irradiance_w_m2": 850.0}}
    for name in ("bev", "baseline"):
        base = load_vehicle(name)
        vehicle = base.model_copy(update={"cabin": CabinParams(**on["cabin"])})
        off_run = _quiet(hevsim.simulate, base, cycle, ambient=35.0)
        on_run = _quiet(hevsim.simulate, vehicle, cycle, ambient=35.0)
        df = on_run.to_dataframe()
        expected_w = 150.0 + (65.0 * 13.0 + 850.0) / 2.5
        assert_allclose(df["climate_power_w"], expected_w)
        extra_j = on_run.audit["accessory_j"] - off_run.audit["accessory_j"]
        assert_allclose(extra_j, expected_w * cycle.duration_s, rtol=2e-3)
        assert abs(on_run.audit["residual_fraction"]) < 1e-3


def test_bad_cabin_inputs_are_refused_naming_the_field(tmp_path):
    with pytest.raises(ValueError, match="cooling_cop"):
        CabinParams(cooling_cop=0.0)
    with pytest.raises(ValueError, match="heater_cop applies to an electric heater"):
        CabinParams(climate_control=True, heater="coolant", heater_cop=2.0)
    with pytest.raises(ValueError, match=r"cabin.setpoint_c would do nothing with the climate"):
        CabinParams(setpoint_c=20.0)
    source = (Path(hevsim.__file__).parent / "vehicles" / "bev.toml").read_text()
    bad = tmp_path / "bev_coolant.toml"
    bad.write_text(source + '\n[cabin]\nclimate_control = true\nheater = "coolant"\n')
    with pytest.raises(HevsimError, match=r"bev_coolant.toml(.|\n)*cabin.heater = 'coolant' needs"):
        load_vehicle(bad)
    typo = tmp_path / "typo.toml"
    typo.write_text(source + "\n[cabin]\nclimate_control = true\nsetpoint_k = 295.0\n")
    with pytest.raises(HevsimError, match=r"typo.toml(.|\n)*cabin.setpoint_k"):
        load_vehicle(typo)


def test_cold_start_hev_runs_with_its_cold_battery(tmp_path):
    """-7 °C soak: the pack starts cold and warms by its own loss; the engine does not stop
    while the cells are too cold to crank it (below 10.3 °C for NiMH)."""
    res = _quiet(
        hevsim.simulate, "hev", _launch_cycle(200.0), initial_temperature=-7.0, ambient=-7.0
    )
    df = res.to_dataframe()
    assert df["battery_temperature_c"].iloc[0] == pytest.approx(-7.0, abs=1e-9)
    assert df["battery_temperature_c"].iloc[-1] > -7.0
    assert res.status["engine_stops"] == 0.0
    assert res.summary["speed_error_peak_km_h"] < 3.2
    assert math.isfinite(res.summary["fuel_kg"]) and res.summary["fuel_kg"] > 0.0
    names = [p.name for p in plot_run(res, tmp_path, prefix="cold")]
    assert names[-1] == "cold_thermal.png" and (tmp_path / "cold_thermal.png").stat().st_size > 0
