"""Reports: the shared atomic PNG save, the component figures (Figs. 4–7) and a run's figures."""

from __future__ import annotations

import dataclasses
import os
import struct

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import hevsim
from hevsim.components.battery import BatteryParams
from hevsim.components.isa import IsaParams
from hevsim.controllers.supervisor import STRATEGY_FIELDS
from hevsim.cycles import DriveCycle
from hevsim.errors import VehicleFileError
from hevsim.reports import figures
from hevsim.reports._io import new_figure, save_figure
from hevsim.reports.run_plots import operating_point_weights, plot_run
from hevsim.sim import maps
from hevsim.units import C_PER_AH, M_S_PER_KM_H

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path) -> tuple[int, int]:
    """(width, height) [px] from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def assert_png(path, min_bytes=10_000):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    assert len(data) > min_bytes, (path, len(data))


def no_temp_files(folder) -> bool:
    return not [p for p in folder.iterdir() if p.name.endswith(".tmp")]


def small_figure():
    fig = new_figure(4.0, 3.0)
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0, 2.0], [0.0, 1.0, 4.0])
    ax.set_xlabel("x [-]")
    return fig


# --- save_figure / new_figure ------------------------------------------------------------------


def test_new_figure_has_its_own_agg_canvas_and_no_pyplot_state():
    from matplotlib._pylab_helpers import Gcf

    before = Gcf.get_num_fig_managers()
    fig = new_figure(5.0, 2.5)
    assert isinstance(fig, Figure)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    np.testing.assert_allclose(fig.get_size_inches(), [5.0, 2.5])
    assert Gcf.get_num_fig_managers() == before  # not registered with pyplot


@pytest.mark.parametrize("size", [(0.0, 3.0), (4.0, -1.0), (float("nan"), 3.0)])
def test_new_figure_refuses_bad_sizes(size):
    with pytest.raises(ValueError, match="figure size must be positive"):
        new_figure(*size)


def test_save_figure_writes_png_of_requested_resolution(tmp_path):
    out = tmp_path / "a" / "b" / "fig.png"
    written = save_figure(small_figure(), out, dpi=50)
    assert written == out
    assert png_size(out) == (200, 150)  # 4 in × 50 dpi, 3 in × 50 dpi
    assert sorted(p.name for p in out.parent.iterdir()) == ["fig.png"]
    save_figure(small_figure(), str(out), dpi=100)  # replaces in place, str path accepted
    assert png_size(out) == (400, 300)
    assert sorted(p.name for p in out.parent.iterdir()) == ["fig.png"]


def test_save_figure_default_dpi_is_150(tmp_path):
    out = save_figure(small_figure(), tmp_path / "d.png")
    assert png_size(out) == (600, 450)


def test_save_figure_gives_normal_permissions(tmp_path):
    old = os.umask(0o027)
    try:
        out = save_figure(small_figure(), tmp_path / "perm.png", dpi=20)
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o640  # 0o644 & ~0o027
    old = os.umask(0o022)
    try:
        save_figure(small_figure(), out, dpi=20)
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o644


@pytest.mark.parametrize("error", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_save_figure_leaves_no_temp_file_when_savefig_raises(tmp_path, monkeypatch, error):
    out = tmp_path / "keep.png"
    save_figure(small_figure(), out, dpi=20)
    before = out.read_bytes()
    fig = small_figure()

    def broken_savefig(*args, **kwargs):
        args[0].write(b"half a png")  # something reached the temporary file first
        raise error

    monkeypatch.setattr(fig, "savefig", broken_savefig)
    with pytest.raises(type(error)):
        save_figure(fig, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]
    assert out.read_bytes() == before  # the previous figure is untouched

    with pytest.raises(type(error)):
        save_figure(fig, tmp_path / "new" / "never.png")
    assert list((tmp_path / "new").iterdir()) == []


@pytest.mark.parametrize("dpi", [0, -10, float("nan")])
def test_save_figure_refuses_bad_dpi(tmp_path, dpi):
    with pytest.raises(ValueError, match="dpi must be positive"):
        save_figure(small_figure(), tmp_path / "x.png", dpi=dpi)
    assert list(tmp_path.iterdir()) == []


def test_existing_plot_modules_use_the_shared_helper(tmp_path, monkeypatch):
    """All four older plot modules clean up through save_figure when savefig fails."""
    from hevsim.components.battery import build_battery_tables
    from hevsim.components.engine import EngineParams
    from hevsim.components.ivt import IvtParams, build_ivt_loss_map
    from hevsim.reports import cycle_plot, electric_plot, engine_plot, ivt_plot
    from hevsim.reports._io import save_figure as shared

    for module in (cycle_plot, electric_plot, engine_plot, ivt_plot):
        assert module.save_figure is shared
        assert module.new_figure is new_figure
        assert not [n for n in vars(module) if "atomic" in n.lower()]

    def broken_savefig(self, *args, **kwargs):
        raise OSError("no space left")

    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    calls = [
        lambda p: cycle_plot.plot_cycle(hevsim.load_cycle("nedc"), p),
        lambda p: electric_plot.plot_battery(build_battery_tables(), p),
        lambda p: engine_plot.plot_engine_friction(EngineParams(), p),
        lambda p: ivt_plot.plot_ivt_loss(build_ivt_loss_map(IvtParams()), p),
    ]
    for i, call in enumerate(calls):
        folder = tmp_path / f"m{i}"
        with pytest.raises(OSError, match="no space left"):
            call(folder / "f.png")
        assert list(folder.iterdir()) == []


# --- component figures ------------------------------------------------------------------------


def test_write_component_figures_baseline(tmp_path):
    out = tmp_path / "maps"
    paths = figures.write_component_figures("baseline", out)
    assert [p.name for p in paths] == [
        "fig4_bsfc_map.png",
        "fig5_isa_efficiency.png",
        "fig6_battery.png",
        "fig7_ivt_loss.png",
        "fig_engine_friction.png",
    ]
    assert list(figures.COMPONENT_FIGURE_NAMES) == [p.name for p in paths]
    for p in paths:
        assert p.parent == out
        assert_png(p)
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)


def test_component_figures_use_the_vehicles_own_or_default_electric_parts(tmp_path, monkeypatch):
    seen = {}

    def record(name):
        def fake(obj, path, *args, **kwargs):
            seen[name] = obj
            path.write_bytes(PNG_SIGNATURE)
            return path

        return fake

    monkeypatch.setattr(figures, "plot_isa_efficiency", record("isa"))
    monkeypatch.setattr(figures, "plot_battery", record("battery"))
    monkeypatch.setattr(figures, "plot_bsfc_map", record("engine"))
    monkeypatch.setattr(figures, "plot_ivt_loss", record("ivt"))
    monkeypatch.setattr(figures, "plot_engine_friction", record("friction"))

    baseline = hevsim.load_vehicle("baseline")
    assert not baseline.is_hybrid
    figures.write_component_figures(baseline, tmp_path / "b")
    assert seen["isa"].max_power_motoring_w == IsaParams().max_power_motoring_w
    np.testing.assert_allclose(seen["battery"].capacity_c, BatteryParams().capacity_ah * C_PER_AH)
    assert seen["friction"] is baseline.engine
    np.testing.assert_allclose(
        seen["engine"].displacement_m3, maps.engine_map(baseline.engine).displacement_m3
    )

    data = baseline.model_dump()
    data.update(
        name="hybrid_test",
        isa=IsaParams(max_power_motoring_w=12000.0).model_dump(),
        battery=BatteryParams(capacity_ah=8.0).model_dump(),
    )
    data["supervisor"]["strategy"] = "ecms"
    for key in STRATEGY_FIELDS["baseline"]:  # the baseline strategy's own, refused by the ECMS
        data["supervisor"].pop(key)
    data["accessory"]["kind"] = "electrical"
    data["powertrain"] = {"architecture": "p1_ivt"}
    hybrid = hevsim.VehicleConfig.model_validate(data)
    assert hybrid.is_hybrid
    figures.write_component_figures(hybrid, tmp_path / "h")
    assert seen["isa"].max_power_motoring_w == 12000.0
    np.testing.assert_allclose(seen["battery"].capacity_c, 8.0 * C_PER_AH)


def test_write_component_figures_unknown_vehicle(tmp_path):
    with pytest.raises(VehicleFileError):
        figures.write_component_figures("no_such_vehicle", tmp_path)


# --- figures of a run -------------------------------------------------------------------------


def short_cycle() -> DriveCycle:
    """Idle 5 s, ramp to 30 km/h in 10 s, cruise 15 s, stop in 8 s, stand 2 s: 40 s."""
    t = np.arange(0.0, 40.5, 0.5)
    v_km_h = np.interp(t, [0.0, 5.0, 15.0, 30.0, 38.0, 40.0], [0.0, 0.0, 30.0, 30.0, 0.0, 0.0])
    return DriveCycle(time_s=t, speed_m_s=v_km_h * M_S_PER_KM_H, name="short", source="test")


@pytest.fixture(scope="module")
def result():
    # the first simulate of a session compiles the kernel (cached on disk afterwards)
    return hevsim.simulate(
        "baseline", short_cycle(), hevsim.SimulationConfig(on_trace_miss="ignore")
    )


def with_channels(result, **channels):
    return dataclasses.replace(result, data={**result.data, **channels})


def test_the_short_run_is_what_the_figures_assume(result):
    assert result.vehicle.name == "baseline" and result.cycle.name == "short"
    np.testing.assert_allclose(result.time_s[-1], 40.0)
    # (10/2 + 15 + 8/2) s × 30/3.6 m/s = 200 m
    np.testing.assert_allclose(result.cycle.distance_m, 200.0, rtol=1e-9)
    assert "soc" not in result.data  # no battery: no SOC channel, no SOC figure


def test_plot_run_writes_four_figures_for_the_baseline(result, tmp_path):
    out = tmp_path / "run" / "figs"
    paths = plot_run(result, out)
    suffixes = ["speed", "engine", "ratio", "operating_points"]
    assert [p.name for p in paths] == [f"baseline_short_{s}.png" for s in suffixes]
    for p in paths:
        assert_png(p)
    assert png_size(paths[0]) == (1500, 900)  # 10 in × 6 in at 150 dpi
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)


def test_plot_run_prefix_is_made_file_safe(result, tmp_path):
    paths = plot_run(result, tmp_path, prefix="../my run/1")
    assert [p.name for p in paths][0] == "my_run_1_speed.png"
    assert all(p.parent == tmp_path for p in paths)
    assert list(tmp_path.parent.glob("*_speed.png")) == []


def test_plot_run_adds_the_soc_figure_when_soc_varies(result, tmp_path):
    t = result.time_s
    hybrid_like = with_channels(
        result,
        soc=0.6 + 0.02 * np.sin(2.0 * np.pi * t / 40.0),
        battery_power_w=5000.0 * np.cos(2.0 * np.pi * t / 40.0),
    )
    paths = plot_run(hybrid_like, tmp_path, prefix="hyb")
    assert [p.name for p in paths][-1] == "hyb_soc.png"
    assert len(paths) == 5
    assert_png(paths[-1])
    # a constant SOC (the baseline's zero, or a pack that never moved) draws no SOC figure
    flat = with_channels(result, soc=np.full_like(t, 0.6))
    assert [p.name for p in plot_run(flat, tmp_path / "flat", prefix="f")][-1] == (
        "f_operating_points.png"
    )


def test_plot_run_marks_a_trace_miss_and_survives_a_never_fuelled_run(result, tmp_path):
    t = result.time_s
    missed = with_channels(
        result,
        vehicle_speed_m_s=result["reference_speed_m_s"] + np.where(t > 20.0, 2.0, 0.0),
        fuel_on=np.zeros_like(t),
        fuel_rate_kg_s=np.zeros_like(t),
    )
    paths = plot_run(missed, tmp_path)
    assert len(paths) == 4
    for p in paths:
        assert_png(p)


def test_plot_run_refuses_what_is_not_a_result(result, tmp_path):
    with pytest.raises(TypeError, match="must be a hevsim Result"):
        plot_run(result.data, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_operating_point_weights_by_hand(result):
    t = result.time_s  # 0, 0.1, ..., 40 s
    assert t.size == 401
    w = np.where(t < 10.0, 100.0, 200.0)
    tq = np.where(t < 10.0, 50.0, 150.0)
    fuelled = t < 19.95  # samples 0..199
    synthetic = with_channels(
        result,
        engine_speed_rad_s=w,
        engine_torque_n_m=tq,
        fuel_on=fuelled.astype(float),
        fuel_rate_kg_s=np.where(fuelled, 1e-3, 0.0),
    )
    speed, torque, seconds = operating_point_weights(synthetic)
    order = np.argsort(speed)
    np.testing.assert_allclose(speed[order], [100.0, 200.0])
    np.testing.assert_allclose(torque[order], [50.0, 150.0])
    # sample 0 stands for 0.05 s, the others 0.1 s: 0.05 + 99 × 0.1 and 100 × 0.1
    np.testing.assert_allclose(seconds[order], [9.95, 10.0], atol=1e-9)

    none = with_channels(result, fuel_on=np.zeros_like(t))
    assert all(a.size == 0 for a in operating_point_weights(none))


def test_operating_point_weights_of_the_run_add_up_to_its_fuelled_time(result):
    speed, torque, seconds = operating_point_weights(result)
    assert seconds.size > 5
    assert np.all(seconds > 0.0)
    # the kernel counts fuelled time per 1 ms step, the log samples it every 0.1 s
    np.testing.assert_allclose(seconds.sum(), result.summary["engine_fuelled_time_s"], atol=0.3)
    # every binned point is a time-weighted mean of real samples: inside their range
    w = result["engine_speed_rad_s"][result["fuel_on"] > 0.5]
    assert w.min() - 1e-9 <= speed.min() and speed.max() <= w.max() + 1e-9
