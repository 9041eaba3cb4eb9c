"""Compiled kernels and packing of the battery: internal-resistance model with a polarisation
lag, coulombic efficiency on charge, and the power limits of its voltage, current and SOC
window (paper §3.2, Fig. 6, Table 5); the lumped cell temperature its loss heats and the
resistance factor against it (:mod:`hevsim.components.battery_thermal`).
"""

from __future__ import annotations

import numpy as np

from ..core import layout as L
from ..core.ambient import cabin_air_temp_k
from ..core.interp import lookup1
from ..core.jit import inline_kernel, kernel
from .battery import BatteryTables
from .grids import grid_descriptor

AUDIT_TERMS = (("battery_loss_j", L.X_E_BATTERY_LOSS, "battery resistive and coulombic losses"),)

#: states it owns: (index, absolute tolerance)
STATES = ((L.X_POLARISATION, 1e-3), (L.X_SOC, 1e-7), (L.X_BATTERY_TEMP_K, 1e-3))
#: log channels it fills
LOG_CHANNELS = (
    "battery_power_w",
    "battery_current_a",
    "battery_voltage_v",
    "soc",
    "battery_temperature_c",
)


@inline_kernel
def battery_resistance_factor(p, tab, temp_k):
    """Cell resistance at ``temp_k`` [K] over the tables' (at the reference temperature) [-];
    exactly 1.0 on a warm start, whose cells stay at the reference."""
    if p[L.P_BATT_THERMAL] < 0.5:
        return 1.0
    return lookup1(tab, p, L.T_BATTERY_R_TEMP, p[L.P_BATT_RT0], p[L.P_BATT_INV_DRT], temp_k)


@inline_kernel
def battery_too_cold_to_crank(p, x):
    """True while the cells are below ``p[P_BATT_COLD_K]`` (resistance over 1.5 times the warm
    value): a hybrid then keeps its engine running, since its cold pack cannot be trusted to
    restart it (the paper HEV's at -7 °C cannot crank the 3.3 L engine while it launches the
    car). Never on a warm start."""
    return p[L.P_BATT_THERMAL] > 0.5 and x[L.X_BATTERY_TEMP_K] < p[L.P_BATT_COLD_K]


@inline_kernel
def battery_heat(x, u, p, dx, loss_w):
    """The cell temperature's derivative: the battery's loss ``loss_w`` [W] in, the cooling
    air out (fan on above its thermostat, natural convection below); 0 on a warm start."""
    if p[L.P_BATT_THERMAL] < 0.5:
        dx[L.X_BATTERY_TEMP_K] = 0.0
        return
    temp_k = x[L.X_BATTERY_TEMP_K]
    if temp_k > p[L.P_BATT_FAN_ON_K]:
        conductance = p[L.P_BATT_CONDUCTANCE_W_K]
    else:
        conductance = p[L.P_BATT_CONDUCTANCE_OFF_W_K]
    cooling_w = conductance * (temp_k - cabin_air_temp_k(p, u))
    dx[L.X_BATTERY_TEMP_K] = (loss_w - cooling_w) * p[L.P_BATT_INV_HEAT_CAPACITY]


@inline_kernel
def battery_flows(x, u, p, tab, dx, p_batt_w):
    """Current [A] and terminal voltage [V] at terminal power ``p_batt_w`` [W] (negative
    charging); writes the SOC, polarisation and cell-temperature derivatives and the battery's
    audit terms."""
    soc = x[L.X_SOC]
    ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    v_term = ocv - x[L.X_POLARISATION]
    current_a = p_batt_w / v_term
    r_factor = battery_resistance_factor(p, tab, x[L.X_BATTERY_TEMP_K])
    if current_a >= 0.0:
        r_ohm = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc) * r_factor
        charge_rate = current_a
    else:
        r_ohm = lookup1(tab, p, L.T_BATTERY_R_CHG, p[L.P_SOC0], p[L.P_INV_DSOC], soc) * r_factor
        # coulombic efficiency on charge (ADVISOR ESS convention)
        charge_rate = current_a * p[L.P_COULOMBIC_EFFICIENCY]
    p_chem_w = ocv * charge_rate
    dx[L.X_POLARISATION] = (r_ohm * current_a - x[L.X_POLARISATION]) * p[L.P_INV_TAU_BATTERY]
    dx[L.X_SOC] = -charge_rate * p[L.P_INV_BATTERY_CAPACITY]
    loss_w = p_chem_w - p_batt_w
    dx[L.X_E_BATTERY_LOSS] = loss_w
    dx[L.X_E_BATTERY_CHEMICAL] = p_chem_w
    battery_heat(x, u, p, dx, loss_w)
    return current_a, v_term


@inline_kernel
def warm_current(p, tab, soc, p_batt_w):
    """(OCV [V], current [A]) of the warm pack at terminal power ``p_batt_w`` [W] (negative
    charging): the smaller root of ``P = (OCV - R I) I`` with the charge or discharge
    resistance, as the plan of a strategy or a bound sees the battery (no polarisation lag);
    the current is NaN beyond the power the pack can deliver."""
    ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    if p_batt_w >= 0.0:
        r_ohm = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    else:
        r_ohm = lookup1(tab, p, L.T_BATTERY_R_CHG, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    disc = ocv * ocv - 4.0 * r_ohm * p_batt_w
    if disc < 0.0:
        return ocv, np.nan
    return ocv, (ocv - np.sqrt(disc)) / (2.0 * r_ohm)


@kernel
def battery_power_limits(p, tab, soc, temp_k):
    """(max discharge, max charge) terminal power [W], both >= 0, from the voltage window, the
    current limits and the SOC limits, with the cells at ``temp_k`` [K] (the MCU and the
    supervisors pass the state's; colder cells have more resistance, so less power within
    the same voltage window)."""
    r_factor = battery_resistance_factor(p, tab, temp_k)
    ocv = lookup1(tab, p, L.T_BATTERY_OCV, p[L.P_SOC0], p[L.P_INV_DSOC], soc)
    r_dis = lookup1(tab, p, L.T_BATTERY_R_DIS, p[L.P_SOC0], p[L.P_INV_DSOC], soc) * r_factor
    r_chg = lookup1(tab, p, L.T_BATTERY_R_CHG, p[L.P_SOC0], p[L.P_INV_DSOC], soc) * r_factor
    i_dis = (ocv - p[L.P_BATT_VMIN]) / r_dis
    if i_dis > p[L.P_BATT_IMAX_DIS]:
        i_dis = p[L.P_BATT_IMAX_DIS]
    if i_dis < 0.0:
        i_dis = 0.0
    p_dis = (ocv - r_dis * i_dis) * i_dis
    i_chg = (p[L.P_BATT_VMAX] - ocv) / r_chg
    if i_chg > p[L.P_BATT_IMAX_CHG]:
        i_chg = p[L.P_BATT_IMAX_CHG]
    if i_chg < 0.0:
        i_chg = 0.0
    p_chg = (ocv + r_chg * i_chg) * i_chg
    if soc <= p[L.P_SOC_MIN]:
        p_dis = 0.0
    if soc >= p[L.P_SOC_MAX]:
        p_chg = 0.0
    return p_dis, p_chg


def pack_battery(tables_b: BatteryTables, p: np.ndarray, tables: dict) -> None:
    """The battery's slots of ``p`` and its tables (any pack that builds
    :class:`~hevsim.components.battery.BatteryTables`)."""
    p[L.P_TAU_BATTERY] = tables_b.voltage_time_constant_s
    p[L.P_BATTERY_CAPACITY] = tables_b.capacity_c
    p[L.P_COULOMBIC_EFFICIENCY] = tables_b.coulombic_efficiency
    p[L.P_SOC0], p[L.P_INV_DSOC] = grid_descriptor(tables_b.soc_grid, "battery SOC")
    p[L.P_SOC_MIN] = tables_b.soc_min
    p[L.P_SOC_MAX] = tables_b.soc_max
    p[L.P_BATT_VMIN] = tables_b.voltage_min_v
    p[L.P_BATT_VMAX] = tables_b.voltage_max_v
    p[L.P_BATT_IMAX_DIS] = tables_b.current_max_discharge_a
    p[L.P_BATT_IMAX_CHG] = tables_b.current_max_charge_a
    tables[L.T_BATTERY_OCV] = tables_b.ocv_v
    tables[L.T_BATTERY_R_DIS] = tables_b.r_discharge_ohm
    tables[L.T_BATTERY_R_CHG] = tables_b.r_charge_ohm
