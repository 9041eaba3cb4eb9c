"""A generator set's best-efficiency line, built before the run from the engine's fuel map and
the generator's loss map: for each electrical power the genset delivers to the DC bus, the
shaft speed and engine torque that give it with least fuel (DESIGN.md §1: expensive
optimisation in tables, not in the 8 ms loop).

In steady state the generator holds the torque the engine gives (``T_g = -T_e``), so at speed
``w`` the bus receives ``P_e = T_e w - P_loss,gen(w, -T_e)``; along each speed of the engine
grid, ``P_e`` rises with ``T_e`` and is inverted by interpolation, the fuel read at that torque,
and the speed of least fuel kept. Points above the engine's full load or the generator's
envelope are infeasible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..components.engine import EngineMap
from ..components.isa import IsaMap
from ..errors import ConfigurationError
from .tables import uniform_interp2


@dataclass(frozen=True)
class GensetLine:
    """The best-efficiency line on a uniform grid of electrical power.

    Attributes
    ----------
    power_grid_w : numpy.ndarray
        Electrical power delivered to the bus [W], uniform from 0 to ``max_power_w``.
    speed_rad_s, engine_torque_n_m, fuel_rate_kg_s : numpy.ndarray
        Shaft speed [rad/s], engine brake torque [N m] and fuel rate [kg/s] at each power.
    efficiency : numpy.ndarray
        Electrical power over fuel power (lower heating value) [-]; 0 at zero power.
    max_power_w : float
        The most electrical power the genset delivers on its speed range [W].
    """

    power_grid_w: np.ndarray
    speed_rad_s: np.ndarray
    engine_torque_n_m: np.ndarray
    fuel_rate_kg_s: np.ndarray
    efficiency: np.ndarray
    max_power_w: float


def build_genset_line(
    engine_map: EngineMap,
    gen_map: IsaMap,
    min_speed_rad_s: float,
    max_speed_rad_s: float,
    n_power: int = 41,
) -> GensetLine:
    """The genset's best-efficiency line between ``min_speed_rad_s`` and ``max_speed_rad_s``
    (both within the engine's and the generator's speed ranges)."""
    top = min(engine_map.max_speed_rad_s, gen_map.max_speed_rad_s)
    if not 0.0 < min_speed_rad_s < max_speed_rad_s <= top * (1.0 + 1e-9):
        raise ConfigurationError(
            f"genset speed range {min_speed_rad_s:.1f}..{max_speed_rad_s:.1f} rad/s must rise "
            f"within 0..{top:.1f} rad/s (the engine's and the generator's maximum speed)"
        )
    w = np.linspace(min_speed_rad_s, max_speed_rad_s, 61)
    t_full = np.minimum(
        np.interp(w, engine_map.speed_grid_rad_s, engine_map.full_load_torque_n_m),
        np.interp(w, gen_map.speed_grid_rad_s, gen_map.max_torque_generating_n_m),
    )
    frac = np.linspace(0.0, 1.0, 101)
    t_e = t_full[:, None] * frac[None, :]  # [speed, torque]
    w2 = np.broadcast_to(w[:, None], t_e.shape)
    loss = uniform_interp2(gen_map.loss_power_w, gen_map.speed_grid_rad_s,
                           gen_map.torque_grid_n_m, w2, -t_e)  # fmt: skip
    p_elec = t_e * w2 - loss
    fuel = np.maximum(
        uniform_interp2(engine_map.fuel_rate_kg_s, engine_map.speed_grid_rad_s,
                        engine_map.torque_grid_n_m, w2, t_e),
        0.0,
    )  # fmt: skip
    p_max = float(np.max(p_elec[:, -1]))
    if p_max <= 0.0:
        raise ConfigurationError("the genset delivers no electrical power on its speed range")
    grid = np.linspace(0.0, p_max, n_power)
    best_fuel = np.full(n_power, np.inf)
    best_w = np.full(n_power, w[0])
    best_t = np.zeros(n_power)
    for i in range(len(w)):
        # P_e rises with torque along one speed (the loss grows slower than T w)
        pe = np.maximum.accumulate(p_elec[i])
        ok = (grid >= pe[0]) & (grid <= pe[-1])
        t_i = np.interp(grid, pe, t_e[i])
        f_i = np.interp(t_i, t_e[i], fuel[i])
        better = ok & (f_i < best_fuel)
        best_fuel[better] = f_i[better]
        best_w[better] = w[i]
        best_t[better] = t_i[better]
    # below the lowest speed's no-load output (loss > 0 at zero torque): the least-speed point
    low = ~np.isfinite(best_fuel)
    best_fuel[low] = fuel[0, 0]
    best_t[low] = 0.0
    eff = np.where(best_fuel > 0.0, grid / (best_fuel * engine_map.fuel_lhv_j_kg), 0.0)
    return GensetLine(grid, best_w, best_t, best_fuel, eff, p_max)
