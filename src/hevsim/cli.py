"""The ``hevsim`` command line (typer + rich)."""

from __future__ import annotations

import dataclasses
import json
import sys
import time
import warnings
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .errors import HevsimError

app = typer.Typer(
    help="hevsim: forward-looking dynamic simulation of hybrid electric vehicle powertrains.",
    no_args_is_help=True,
    add_completion=False,
)
cycles_app = typer.Typer(help="Drive cycles: list them, show one.", invoke_without_command=True)
app.add_typer(cycles_app, name="cycles")
vehicles_app = typer.Typer(
    help="Vehicles and architectures: list them, show one vehicle file with its sources.",
    invoke_without_command=True,
)
app.add_typer(vehicles_app, name="vehicles")
vehicle_app = typer.Typer(help="Build a vehicle file from published data (the EPA test-car list).")
app.add_typer(vehicle_app, name="vehicle")


def _register_faces() -> None:
    """Command groups that live with their own packages."""
    from .calibration.cli import calibrate_cmd
    from .cosim.fmi_cli import fmu_app
    from .sweeps.cli import optimize_cmd, sensitivity_cmd, sweep_app
    from .validation.cli import validate_app

    app.add_typer(sweep_app, name="sweep")
    app.command("optimize")(optimize_cmd)
    app.command("sensitivity")(sensitivity_cmd)
    app.add_typer(fmu_app, name="fmu")
    app.command("calibrate")(calibrate_cmd)
    app.add_typer(validate_app, name="validate")


_register_faces()


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"hevsim {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version and exit"
    ),
) -> None:
    """hevsim: forward-looking dynamic simulation of hybrid electric vehicle powertrains."""


# wide tables stay whole when the output is a file or a pipe
console = Console(width=None if sys.stdout.isatty() else 160)
err_console = Console(stderr=True)


def _print_warnings(caught) -> None:
    for w in caught:
        err_console.print(f"[yellow]warning:[/] {escape(str(w.message))}")


_OPTION_OF_FIELD = {
    "communication_interval_s": "--dt",
    "log_interval_s": "--log-interval",
    "solver": "--solver",
    "fidelity": "--fidelity",
    "ambient.temperature_c": "--ambient-temperature",
    "ambient.pressure_kpa": "--ambient-pressure",
    "initial_temperature_c": "--initial-temperature",
}


def _config_from_options(fields: dict):
    """A SimulationConfig from command-line values; errors name the option, not pydantic."""
    from .errors import ConfigurationError
    from .sim import SimulationConfig

    try:
        return SimulationConfig.coerce(fields, where="@")
    except ConfigurationError as exc:
        message = str(exc)
        for field, option in _OPTION_OF_FIELD.items():
            message = message.replace(f"@.{field}", f"{option} ({field})")
        message = message.replace("@: ", "").replace("@.", "")
        raise ConfigurationError(message) from None


def _wall_times(result, total_s: float) -> dict[str, float]:
    """Where the wall time [s] of one ``simulate`` call went: the main run, the SOC-correction
    runs, and the rest (loading, packing, compiling, summarising)."""
    main = float(result.summary.get("wall_time_s", 0.0))
    soc = float(result.summary.get("soc_correction_wall_time_s", 0.0))
    kernels = float(result.summary.get("kernels_wall_time_s", main + soc))
    return {
        "total": total_s,
        "main_run": main,
        "soc_correction_runs": soc,
        "kernels": kernels,
        "other": max(total_s - kernels, 0.0),
    }


def _wall_time_line(t: dict[str, float]) -> str:
    parts = [f"main run {t['main_run']:.2f} s"]
    if t["soc_correction_runs"] > 0:
        parts.append(
            f"2 SOC-correction runs {t['soc_correction_runs']:.2f} s beside it "
            f"(threads: {t['kernels']:.2f} s for the three)"
        )
    parts.append(f"loading, packing and the rest {t['other']:.2f} s")
    return f"wall time {t['total']:.2f} s in all: " + ", ".join(parts)


def _compile_notice(*vehicles) -> None:
    """Say on stderr that the first run compiles, so 15 s of silence is not a hang."""
    from .sim.jitcache import COMPILE_NOTICE, kernels_need_compiling

    if any(kernels_need_compiling(vehicle=v) for v in vehicles or ("baseline",)):
        err_console.print(COMPILE_NOTICE)


def _fail(exc: Exception) -> None:
    message = str(exc)
    if isinstance(exc, OSError) and not isinstance(exc, HevsimError) and exc.strerror:
        message = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    # one line, however long: messages name files and commands
    err_console.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True)
    raise typer.Exit(code=getattr(exc, "exit_code", 2))


@cycles_app.callback()
def cycles_list(ctx: typer.Context) -> None:
    """List the built-in drive cycles with their statistics."""
    if ctx.invoked_subcommand is not None:
        return
    from .cycles import BUILTIN_CYCLES, builtin_cycle

    table = Table(title="Built-in drive cycles")
    for col in (
        "name",
        "duration s",
        "distance km",
        "mean km/h",
        "max km/h",
        "idle %",
        "max accel m/s²",
        "max decel m/s²",
        "description",
    ):
        table.add_column(col, justify="left" if col in ("name", "description") else "right")
    for name, description in BUILTIN_CYCLES.items():
        s = builtin_cycle(name).stats()
        table.add_row(
            name,
            f"{s['duration_s']:.0f}",
            f"{s['distance_km']:.3f}",
            f"{s['mean_speed_km_h']:.1f}",
            f"{s['max_speed_km_h']:.1f}",
            f"{100 * s['idle_fraction']:.1f}",
            f"{s['max_acceleration_m_s2']:.2f}",
            f"{s['max_deceleration_m_s2']:.2f}",
            description,
        )
    console.print(table)


@cycles_app.command("show")
def cycles_show(
    name: str = typer.Argument(..., help="built-in name or CSV path"),
    plot: Path | None = typer.Option(None, "--plot", help="write a PNG of the trace here"),
    speed_unit: str | None = typer.Option(None, help="speed unit of a CSV: m/s, km/h, mph"),
) -> None:
    """Show one cycle's statistics, and draw it with --plot."""
    from .cycles import load_cycle

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            cycle = load_cycle(name, speed_unit=speed_unit)
    except (HevsimError, ValueError) as exc:
        _fail(exc)
    _print_warnings(caught)
    table = Table(title=escape(f"{cycle.name} — {cycle.source}"))
    table.add_column("statistic")
    table.add_column("value", justify="right")
    for key, value in cycle.stats().items():
        table.add_row(key, f"{value:.4g}")
    console.print(table)
    if cycle.time_shift_s:
        console.print(
            f"note: the file's time starts at {cycle.time_shift_s:g} s; the cycle is shifted to "
            "start at 0 s and is simulated as shown"
        )
    if cycle.ambient_key is not None:
        console.print(escape(_cycle_ambient_line(cycle)))
    if plot is not None:
        from .reports.cycle_plot import plot_cycle

        try:
            console.print(f"wrote {plot_cycle(cycle, plot)}")
        except OSError as exc:
            _fail(exc)


def _cycle_ambient_line(cycle) -> str:
    """What a cycle's ambient columns give, and what they are keyed on."""
    parts = [f"{label} {text}" for label, text in cycle.ambient_ranges().items()]
    if cycle.ambient_key == "distance":
        along = f"along the distance driven (0 to {cycle.ambient_distance_m[-1] / 1000.0:g} km)"
    else:
        along = "along time"
    return f"ambient: {', '.join(parts)}, {along}; it overrides the run's ambient"


@vehicles_app.callback()
def vehicles_list(ctx: typer.Context) -> None:
    """List the built-in vehicles and the architectures they are assembled by."""
    if ctx.invoked_subcommand is not None:
        return
    from .architectures import ARCHITECTURES
    from .vehicles import load_vehicle, vehicle_names

    table = Table(title="Built-in vehicles")
    for col in ("name", "architecture", "test mass kg", "description"):
        table.add_column(col, justify="right" if col == "test mass kg" else "left")
    for name in vehicle_names():
        try:
            vehicle = load_vehicle(name)
        except HevsimError as exc:
            _fail(exc)
        table.add_row(
            name,
            vehicle.architecture_name,
            f"{vehicle.test_mass_kg:.1f}",
            escape(vehicle.description),
        )
    console.print(table)
    table = Table(title=escape("Architectures ([powertrain] architecture = ...)"))
    for col in ("architecture", "tables it needs", "description"):
        table.add_column(col)
    for arch in ARCHITECTURES.values():
        table.add_row(
            arch.name, escape(", ".join(f"[{t}]" for t in arch.required_tables)), arch.description
        )
    console.print(table)


@vehicles_app.command("show")
def vehicles_show(
    name: str = typer.Argument(..., help="built-in name or TOML path"),
) -> None:
    """Print a vehicle file as written, with the source of every value beside it, and what
    it resolves to (architecture, test mass)."""
    from .vehicles import load_vehicle, vehicle_text

    try:
        vehicle = load_vehicle(name)
        source, text = vehicle_text(name)
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)
    console.print(f"[bold]{escape(source)}[/]", soft_wrap=True)
    console.print(escape(text.rstrip()), soft_wrap=True, highlight=False)
    console.print(
        f"[bold]resolves to:[/] architecture {vehicle.architecture_name}; test mass "
        f"{escape(vehicle.mass_report)}",
        soft_wrap=True,
    )


@vehicle_app.command("from-epa")
def vehicle_from_epa(
    file: Path = typer.Argument(
        None, help="EPA test-car CSV; default: the shipped development half of model year 2022"
    ),
    make: str = typer.Option(None, "--make", help="Represented Test Veh Make (any case)"),
    model: str = typer.Option(None, "--model", help="Represented Test Veh Model (any case)"),
    test_vehicle_id: str = typer.Option(None, "--id", help="Test Vehicle ID"),
    line: int = typer.Option(None, "--line", help="the record holding this line of the file"),
    output: Path = typer.Option(None, "--output", "-o", help="write the TOML here, not stdout"),
) -> None:
    """Build a vehicle file from one record of the EPA test-car list: print it (or write it
    with -o); several matches are listed with what tells them apart."""
    from .vehicles.epa import (
        build_vehicle,
        builds_as,
        default_test_cars_path,
        find_records,
        read_test_cars,
    )

    try:
        path = file if file is not None else default_test_cars_path()
        records = find_records(read_test_cars(path), make, model, test_vehicle_id)
        if line is not None:
            records = [r for r in records if line in r.lines]
        if len(records) != 1:
            if not records:
                raise HevsimError(f"{path}: no record matches the --make/--model/--id/--line given")
            table = Table(title=f"{len(records)} records match: choose with --id and --line")
            cols = ("make", "model", "test vehicle id", "config", "lines", "trans", "ETW lb")
            for col in (*cols, "builds as"):
                table.add_column(col)
            for r in records[:50]:
                table.add_row(
                    escape(r.make),
                    escape(r.model),
                    escape(r.test_vehicle_id),
                    r.configuration,
                    ",".join(map(str, r.lines[:4])),
                    escape(r.transmission_code),
                    f"{r.equivalent_test_weight_lb:g}",
                    escape(builds_as(r)),
                )
            console.print(table)
            raise typer.Exit(code=2)
        text = build_vehicle(records[0])
        if output is None:
            typer.echo(text, nl=False)
        else:
            output.write_text(text, encoding="utf-8")
            console.print(f"wrote {escape(str(output))} ({escape(records[0].label)})")
    except (HevsimError, OSError) as exc:
        _fail(exc)


@app.command()
def maps(
    out: Path = typer.Option(Path("out/maps"), "--out", help="folder for the figures"),
    vehicle: str = typer.Option("hev", help="vehicle whose components to draw"),
) -> None:
    """Write the paper's Figures 4–7 (BSFC map, ISA efficiency, battery, IVT loss) as PNGs."""
    from .reports.figures import write_component_figures

    try:
        paths = write_component_figures(vehicle, out)
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)
    for path in paths:
        console.print(f"wrote {path}")


@app.command()
def size(
    curb_mass: float = typer.Option(1594.0, "--curb-mass", help="curb mass [kg]"),
    gross_mass: float = typer.Option(2200.0, "--gross-mass", help="gross vehicle mass [kg]"),
) -> None:
    """Apply the paper's §2 sizing rules: engine power and size, ISA rating."""
    from .sizing import size_vehicle

    try:
        s = size_vehicle(curb_mass, gross_mass)
    except ValueError as exc:
        _fail(exc)
    table = Table(title=f"Sizing (paper §2) for {curb_mass:g} kg curb, {gross_mass:g} kg gross")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("rule")
    table.add_row(
        "engine peak power",
        f"{s.engine_peak_power_w / 1000:.1f} kW",
        "93.2 kW per 1000 kg curb mass",
    )
    table.add_row("engine displacement", f"{s.engine_displacement_l:.2f} L", "45.4 kW/L")
    table.add_row(
        "ISA power (mass scaling)",
        f"{s.isa_power_w / 1000:.1f} kW",
        "Civic 10 kW @ 1200 kg → Accord 12 kW @ 1600 kg, linear",
    )
    table.add_row(
        "ISA motoring / generating",
        f"{s.isa.motoring_power_w / 1000:.1f} / {s.isa.generating_power_w / 1000:.1f} kW",
        "Accord 12/14 kW × 1.25",
    )
    table.add_row("ISA torque", f"±{s.isa.max_torque_n_m:.0f} N·m", "Accord ±136 N·m × 1.25")
    console.print(table)


@app.command("compile")
def compile_cmd(
    vehicle: list[str] | None = typer.Option(
        None, "--vehicle", "-v", help="built-in vehicle (repeatable); default: all"
    ),
) -> None:
    """Compile the simulation kernels now (every built-in architecture variant), so no run
    waits for the compiler. `pip install .` already does this; an editable install or a wheel
    built on another machine compiles on first use, or here."""
    from .precompile import compile_variant, variants
    from .sim.jitcache import kernel_cache_dir

    try:
        todo = list(variants(vehicle or None))
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)
    for variant, config in todo:
        with err_console.status(f"compiling {variant} ({config.name})…"):
            seconds = compile_variant(config)
        console.print(f"{variant}: {seconds:.1f} s")
    console.print(f"kernels cached in {kernel_cache_dir()}", soft_wrap=True)


@app.command()
def run(
    vehicle: str = typer.Option("baseline", "--vehicle", "-v", help="built-in name or TOML path"),
    cycle: str = typer.Option("ftp75", "--cycle", "-c", help="built-in name or CSV path"),
    out: Path | None = typer.Option(
        None,
        "--out",
        help="save the run: .hevsim (whole result, for `hevsim report`/`plot`), "
        ".csv, .parquet or .mf4 (time series)",
    ),
    out_format: str | None = typer.Option(
        None, "--format", help="format of --out when not its extension: hevsim, csv, parquet, mdf4"
    ),
    plot: Path | None = typer.Option(None, "--plot", help="folder for the run's figures"),
    dt: float | None = typer.Option(
        None, "--dt", help="communication interval [s]; default 0.001 (full), 0.004 (fast)"
    ),
    log_interval: float = typer.Option(0.1, "--log-interval", help="log interval [s]"),
    solver: str | None = typer.Option(
        None, help="adaptive (default) or rk4; the fast fidelity sets its own (heun)"
    ),
    fidelity: str = typer.Option(
        "full",
        "--fidelity",
        help="full (the paper's: 1 ms, adaptive) or fast (4 ms, fixed Heun, 1 kHz controllers "
        "at 4 ms; about 3x faster, fuel within 0.3 %)",
    ),
    as_json: bool = typer.Option(
        False, "--json", help="print the summary as JSON on stdout (every message on stderr)"
    ),
    speed_unit: str | None = typer.Option(
        None, "--speed-unit", help="speed unit of a CSV cycle's bare 'speed' column: m/s, km/h, mph"
    ),
    strict: bool = typer.Option(
        False, "--strict", help="exit with code 1 when the run misses the cycle's speed trace"
    ),
    with_score: bool = typer.Option(
        True,
        "--score/--no-score",
        help="beside the run, the least fuel any strategy could burn (the dynamic-programming "
        "bound, `hevsim optimal`) and how far the run is from it",
    ),
    ambient_temperature: float | None = typer.Option(
        None, "--ambient-temperature", help="ambient air temperature [°C]; default 20"
    ),
    ambient_pressure: float | None = typer.Option(
        None, "--ambient-pressure", help="ambient pressure [kPa]; default 101.325 (sea level)"
    ),
    initial_temperature: float | None = typer.Option(
        None,
        "--initial-temperature",
        help="a cold start: engine, battery and cabin soaked at this temperature [°C]; "
        "default: a hot start (everything warm); --plot then adds the warm-up figure",
    ),
) -> None:
    """Simulate one vehicle on one cycle and print the summary."""
    from .cycles import load_cycle
    from .reports.export import format_for, require_writer, save
    from .sim import simulate
    from .sim.result_file import _encode_numbers
    from .vehicles import load_vehicle

    say = err_console if as_json else console  # with --json, stdout holds the JSON only
    try:
        if out is not None:
            # refuse a bad --out/--format, or one whose extra is missing, before simulating
            require_writer(format_for(out, out_format))
        options = {
            "communication_interval_s": dt,
            "log_interval_s": log_interval,
            "solver": solver,
            "fidelity": fidelity,
            "initial_temperature_c": initial_temperature,
        }
        ambient = {"temperature_c": ambient_temperature, "pressure_kpa": ambient_pressure}
        if any(v is not None for v in ambient.values()):
            options["ambient"] = {k: v for k, v in ambient.items() if v is not None}
        # unset options take the fidelity's own values
        config = _config_from_options({k: v for k, v in options.items() if v is not None})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            the_cycle = load_cycle(cycle, speed_unit=speed_unit)
            the_vehicle = load_vehicle(vehicle)
            _compile_notice(the_vehicle)
            started = time.perf_counter()
            result = simulate(the_vehicle, the_cycle, config)
            total_s = time.perf_counter() - started
            the_score = _score_or_none(result) if with_score else None
    except (HevsimError, ValueError) as exc:
        _fail(exc)
    _print_warnings(caught)
    if as_json:
        doc = {
            "summary": _encode_numbers(result.summary),
            "audit": _encode_numbers(result.audit),
            "warnings": [str(w.message) for w in caught],
            "trace_missed": bool(result.warnings),
            "wall_time_s": _wall_times(result, total_s),
        }
        if the_score is not None:
            doc["score"] = {
                "quantity": the_score.quantity,
                "forward": the_score.forward,
                "bound": the_score.bound,
                "forward_excess": the_score.excess,
                "caveat": the_score.caveat,
                "bound_wall_time_s": the_score.optimal.summary["wall_time_s"],
                "by_phase": [dataclasses.asdict(share) for share in the_score.by_phase()],
            }
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        table = Table(title=escape(f"{result.vehicle.name} on {result.cycle.name}"))
        table.add_column("quantity")
        table.add_column("value", justify="right")
        table.add_column("unit")
        for label, value, unit in result.summary_rows():
            table.add_row(label, value, unit)
        for label, value, unit in _score_rows(the_score):
            table.add_row(label, value, unit)
        console.print(table)
        console.print(_wall_time_line(_wall_times(result, total_s)))
    if out is not None:
        try:
            say.print(f"wrote {save(result, out, out_format)}")
        except (HevsimError, OSError) as exc:
            _fail(exc)
    if plot is not None:
        from .reports.run_plots import plot_run

        try:
            for path in plot_run(result, plot):
                say.print(f"wrote {path}")
            if the_score is not None:
                from .reports.optimal_plot import plot_score
                from .reports.run_plots import safe_prefix

                name = safe_prefix(f"{result.vehicle.name}_{result.cycle.name}_score.png")
                say.print(f"wrote {plot_score(the_score, Path(plot) / name)}")
        except OSError as exc:
            _fail(exc)
    if strict and result.warnings:
        err_console.print("[bold red]error:[/] the run missed the speed trace (--strict)")
        raise typer.Exit(code=1)


def _score_or_none(result):
    """The run's score against the bound, or None for an architecture without one."""
    from .optimal import score
    from .optimal.dp import SUPPORTED

    if result.vehicle.architecture.name not in SUPPORTED:
        return None
    return score(result, record=True)


def _score_rows(the_score) -> list[tuple[str, str, str]]:
    if the_score is None:
        return []
    if the_score.quantity == "fuel_kg":
        bound = ("fuel, least possible (DP bound)", f"{1000 * the_score.bound:.1f}", "g")
    else:
        bound = ("battery energy, backward", f"{the_score.bound:.3f}", "kWh")
    rows = [bound, ("score", the_score.label, "")]
    if the_score.caveat:
        rows.append(("score: note", the_score.caveat, ""))
    if the_score.quantity == "fuel_kg":
        scale, digits, unit = 1000.0, 1, "g, run / bound"
    else:
        scale, digits, unit = 1.0, 3, "kWh, run / bound"
    for share in the_score.by_phase():
        pair = f"{scale * share.forward:.{digits}f} / {scale * share.bound:.{digits}f}"
        rows.append((f"  {share.phase} ({share.seconds:.0f} s)", pair, unit))
    return rows


@app.command()
def optimal(
    vehicle: str = typer.Argument(..., help="built-in name or TOML path"),
    cycle: str = typer.Argument(..., help="built-in name or CSV path"),
    final_soc: float | None = typer.Option(
        None, "--final-soc", help="SOC to end at (default: the initial SOC, charge-sustaining)"
    ),
    soc_step: float = typer.Option(0.0005, "--soc-step", help="SOC grid step [-]"),
    paid_starts: bool = typer.Option(
        False,
        "--paid-starts",
        help="p1_ivt: every engine start draws the input shaft's kinetic energy at the start "
        "speed from the battery (the engine's state joins the SOC in the recursion)",
    ),
    out: Path | None = typer.Option(None, "--out", help="save the trace: .csv or .npz"),
    plot: Path | None = typer.Option(None, "--plot", help="write the bound's figure (PNG)"),
    as_json: bool = typer.Option(False, "--json", help="print the summary as JSON"),
) -> None:
    """The least fuel any strategy could burn: a backward dynamic-programming bound on the
    vehicle's own maps (hybrid: over SOC, engine mode, speed and torque split; conventional:
    the backward minimum fuel; BEV: the backward energy)."""
    from .optimal import OptimalSettings
    from .optimal import optimal as solve
    from .sim.result_file import _encode_number

    try:
        if soc_step <= 0 or soc_step > 0.05:
            from .errors import ConfigurationError

            raise ConfigurationError(f"--soc-step {soc_step:g}: expected 0 < step <= 0.05")
        bound = solve(
            vehicle,
            cycle,
            final_soc=final_soc,
            settings=OptimalSettings(soc_step=soc_step, paid_starts=paid_starts),
        )
    except (HevsimError, ValueError) as exc:
        _fail(exc)
    if as_json:
        doc = {k: v if isinstance(v, str) else _encode_number(v) for k, v in bound.summary.items()}
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        table = Table(
            title=escape(
                f"{bound.summary['vehicle']} on {bound.summary['cycle']}: "
                "the best any strategy could do"
            )
        )
        table.add_column("quantity")
        table.add_column("value", justify="right")
        table.add_column("unit")
        for label, value, unit in bound.summary_rows():
            table.add_row(label, value, unit)
        console.print(table)
    say = err_console if as_json else console
    try:
        if out is not None:
            say.print(f"wrote {bound.save(out)}")
        if plot is not None:
            from .reports.optimal_plot import plot_optimal

            say.print(f"wrote {plot_optimal(bound, plot)}")
    except (HevsimError, OSError) as exc:
        _fail(exc)


@app.command()
def compare(
    vehicles: list[str] = typer.Argument(..., help="built-in names or TOML paths"),
    cycle: list[str] = typer.Option(
        ["ftp75", "hwfet"], "--cycle", "-c", help="built-in name or CSV path; repeat for more"
    ),
    plot: Path | None = typer.Option(None, "--plot", help="PNG file for the bar chart"),
    fidelity: str = typer.Option("full", "--fidelity", help="full or fast (as hevsim run)"),
) -> None:
    """Run several vehicles on the same cycles and show them side by side."""
    from .reports.vehicle_compare import compare as compare_runs
    from .reports.vehicle_compare import plot_comparison

    try:
        config = _config_from_options({"fidelity": fidelity})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with console.status(f"running {len(vehicles)} vehicle(s) on {len(cycle)} cycle(s)"):
                comparison = compare_runs(vehicles, cycle, config)
    except (HevsimError, ValueError) as exc:
        _fail(exc)
    _print_warnings(caught)
    table = Table(title="hevsim compare")
    for name, justify in (
        ("cycle", "left"),
        ("vehicle", "left"),
        ("consumption", "right"),
        ("mpg (US)", "right"),
        ("energy [kWh/100 km]", "right"),
        ("speed error rms / peak [km/h]", "right"),
        ("shifts/km", "right"),
        ("SOC final [%]", "right"),
    ):
        table.add_column(name, justify=justify)
    for r in comparison.rows():
        mpg, shifts, soc = r["fuel_economy_mpg_us"], r["shifts_per_km"], r["soc_final"]
        table.add_row(
            escape(str(r["cycle"])),
            escape(str(r["vehicle"])),
            f"{r['consumption']:.2f} {r['consumption_unit']}",
            "-" if mpg != mpg else f"{mpg:.1f}",
            f"{r['energy_kwh_per_100km']:.1f}",
            f"{r['speed_error_rms_km_h']:.2f} / {r['speed_error_peak_km_h']:.2f}",
            "-" if shifts != shifts else f"{shifts:.2f}",
            "-" if soc != soc else f"{100.0 * soc:.1f}",
        )
    console.print(table)
    if plot is not None:
        try:
            console.print(f"wrote {plot_comparison(comparison, plot)}")
        except OSError as exc:
            _fail(exc)


@app.command()
def paper(
    out: Path = typer.Option(Path("out/paper"), "--out", help="folder for tables and figures"),
    workers: int = typer.Option(
        1, "--workers", "-w", min=1, help="run the eight simulations in this many processes"
    ),
) -> None:
    """Reproduce the paper: run baseline and HEV on its four cycles, print Tables 7-9 beside
    the paper's, write Figures 4-7 and 11, the speed traces and report.md."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from .reports.paper import reproduce_paper

    try:
        _compile_notice("baseline", "hev")
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total}"),
            TimeElapsedColumn(),
            console=err_console,
            transient=True,
        ) as progress:
            task = progress.add_task("simulating", total=8)

            def on_run(vehicle: str, cycle: str, index: int, total: int) -> None:
                progress.update(
                    task, completed=index, total=total, description=f"{vehicle} on {cycle}"
                )

            rep = reproduce_paper(out, on_run=on_run, workers=workers)
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)
    print_paper_tables(rep, console)
    console.print(
        f"wrote {escape(str(rep.report_path))}, {escape(str(rep.html_path))}, "
        f"{len(rep.figures)} figures and {len(rep.run_files)} runs (.hevsim, for `hevsim plot` "
        f"and `hevsim report`) in {escape(str(rep.runs_dir))}"
    )


def print_paper_tables(rep, to: Console) -> None:
    """Tables 7-9 of a reproduction, each readable at 80 columns (Table 9 in two parts)."""
    from rich import box

    from .reports.paper import (
        BOUND_HEADER,
        TABLE7_HEADER,
        TABLE8_HEADER,
        TABLE9_HEADER,
        WHERE_HEADER,
    )

    rows9 = rep.table9_rows()
    tables = [
        ("Table 7 — vehicle speed error [km/h]", TABLE7_HEADER, rep.table7_rows()),
        ("Table 8 — HEV state of charge [%]", TABLE8_HEADER, rep.table8_rows()),
        (
            "Table 9 — fuel economy [km/L]",
            [
                "cycle",
                "base ours",
                "base paper",
                "diff",
                "HEV ours",
                "HEV corr.",
                "HEV paper",
                "diff",
            ],
            [r[:8] for r in rows9],
        ),
        (
            "Table 9 — improvement of the HEV over the baseline [%]",
            ["cycle", *TABLE9_HEADER[8:]],
            [[r[0], *r[8:]] for r in rows9],
        ),
    ]
    if getattr(rep, "scores", None):
        tables.append(
            (
                "The best possible (DP bound on the same maps) and each run's distance from it",
                BOUND_HEADER,
                rep.bound_rows(),
            )
        )
        tables.append(
            ("Where the HEV spends what its bound does not: run / bound [g]", WHERE_HEADER,
             rep.where_rows())
        )  # fmt: skip
    for title, header, rows in tables:
        table = Table(title=escape(title), box=box.SIMPLE_HEAD, padding=(0, 1))
        for col in header:
            # headers wrap at spaces; numbers never do (a cell showing '10.…' is no use)
            table.add_column(col, justify="right")
        for row in rows:
            table.add_row(*row)
        to.print(table)


def _load_results(paths: list[Path]):
    from .sim.result import load_result

    return [load_result(p) for p in paths]


def _note_unpaired(runs) -> None:
    """Say on stderr when some runs have no run on the same cycle to be compared with."""
    from .reports.compare import unpaired_note
    from .reports.plots import run_labels

    note = unpaired_note(runs, run_labels(runs))
    if note:
        err_console.print(f"note: {escape(note)}")


@app.command("plot")
def plot_cmd(
    results: list[Path] = typer.Argument(..., help="one or more .hevsim files (overlaid)"),
    kind: str = typer.Option(
        ..., "--kind", "-k", help="speed, soc, engine, bsfc, isa, ratio, energy or fuel"
    ),
    out: Path = typer.Option(..., "--out", help="PNG file to write"),
    weight: str = typer.Option("time", "--weight", help="bsfc: weight points by time or fuel"),
) -> None:
    """Draw one plot of a saved run, or of several overlaid (baseline vs HEV)."""
    from .reports.plots import PLOT_KINDS, WEIGHTS, plot

    try:
        if kind not in PLOT_KINDS:
            raise ValueError(f"unknown --kind {kind!r}; choose one of {', '.join(PLOT_KINDS)}")
        if weight not in WEIGHTS:
            raise ValueError(f"--weight must be one of {', '.join(WEIGHTS)}, got {weight!r}")
        runs = _load_results(results)
        console.print(f"wrote {plot(runs, kind, out, weight=weight)}")
        _note_unpaired(runs)
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)


@app.command("report")
def report_cmd(
    results: list[Path] = typer.Argument(..., help="one or more .hevsim files (compared)"),
    out: Path = typer.Option(Path("report.html"), "--out", help="HTML file to write"),
    title: str | None = typer.Option(None, "--title", help="heading of the report"),
) -> None:
    """Write one self-contained HTML report (vehicle, cycle, summary, energy audit, figures)."""
    from .reports.html import write_html_report

    try:
        runs = _load_results(results)
        console.print(f"wrote {write_html_report(runs, out, title=title)}")
        _note_unpaired(runs)
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)


def main() -> None:
    """Entry point of the ``hevsim`` console script."""
    app()


if __name__ == "__main__":
    main()


@app.command()
def perf(
    vehicles: list[str] = typer.Argument(..., help="built-in names or vehicle TOML paths"),
    tests: str | None = typer.Option(
        None,
        "--tests",
        help="comma-separated: standing_start, passing, top_speed, gradeability, "
        "speed_on_grade, launch (default: all)",
    ),
    assist: str = typer.Option(
        "full", "--assist", help="a hybrid's ISA at WOT: full (its envelope), none, builtin"
    ),
    plot: Path | None = typer.Option(None, "--plot", help="PNG of speed against time of the runs"),
    as_json: bool = typer.Option(False, "--json", help="print the figures as JSON"),
) -> None:
    """Performance tests (WOT 0-100 km/h, passing, quarter mile, top speed, gradeability,
    launch on a grade) printed beside each vehicle's targets table."""
    from .fileio import output_error
    from .perf import performance
    from .perf.maneuvers import ASSIST_MODES, TESTS
    from .vehicles import load_vehicle
    from .vehicles.targets import FIGURES

    chosen = None if tests is None else [t.strip() for t in tests.split(",") if t.strip()]
    try:
        if assist not in ASSIST_MODES:
            raise HevsimError(f"--assist: one of {', '.join(ASSIST_MODES)}, got {assist!r}")
        for t in chosen or ():
            if t not in TESTS:
                raise HevsimError(f"--tests: unknown test {t!r}; known: {', '.join(TESTS)}")
        loaded = [load_vehicle(v) for v in vehicles]
        if plot is not None:  # before minutes of runs, not after
            try:
                plot.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise output_error(plot, exc) from exc
        _compile_notice(*loaded)
        results = []
        start = time.perf_counter()
        for v in loaded:
            with console.status(f"performance tests of {v.name} ..."):
                results.append(performance(v, chosen, assist=assist))
        wall_s = time.perf_counter() - start
    except (HevsimError, ValueError, OSError) as exc:
        _fail(exc)
    if as_json:
        print(json.dumps({r.vehicle.name: r.figures for r in results}, indent=2))
        return
    table = Table(title=f"performance (assist: {assist})")
    table.add_column("figure")
    table.add_column("unit")
    for r in results:
        table.add_column(r.vehicle.name, justify="right")
        table.add_column("target", justify="right")
    names = [n for n in FIGURES if any(n in r.figures for r in results)]
    for name in names:
        cells = [FIGURES[name].label, FIGURES[name].unit]
        for r in results:
            value = r.figures.get(name)
            target = r.targets.get(name)
            at_limit = "≥ " if name in r.notes else ""
            cells.append("" if value is None else f"{at_limit}{value:.2f}")
            if target is None:
                cells.append("")
            else:
                ok = next(row["met"] for row in r.rows() if row["figure"] == name)
                word = "<=" if FIGURES[name].bound == "max" else ">="
                cells.append(f"[{'green' if ok else 'red'}]{word} {target:g}[/]")
        table.add_row(*cells)
    console.print(table)
    for r in results:
        for name, note in r.notes.items():
            console.print(f"{escape(r.vehicle.name)}: {name}: {escape(note)}")
    console.print(f"wall time {wall_s:.1f} s")
    if plot is not None:
        from .perf.plots import plot_performance

        try:
            plot_performance(results, plot)
        except (HevsimError, OSError) as exc:
            _fail(exc)
        console.print(f"wrote {plot}")
