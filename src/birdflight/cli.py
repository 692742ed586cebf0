"""The ``birdflight`` command: parse arguments, call the layers below, report."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from .scenario import ScenarioError, ended_at_once, load

app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="Animate bird flight from physics."
)
console = Console(stderr=True)

ScenarioArg = Annotated[Path, typer.Argument(help="Scenario TOML file")]


def _fail(msg: str, code: int = 2) -> None:
    console.print(f"[bold red]error:[/] {escape(msg)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _progress(*counts: TextColumn) -> Progress:
    """A progress bar on the terminal (none when output is not one): description, bar, the
    given count columns, time remaining; gone when done."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        *counts,
        TimeRemainingColumn(),
        console=console,
        transient=True,
        disable=not console.is_terminal,
    )


def _need_gltf(what: str) -> None:
    """Fail before anything is simulated or written when the glTF writer is not installed."""
    try:
        import pygltflib  # noqa: F401
    except ImportError as err:
        _fail(
            f"{what} needs the 'render' extra ({err}): bash scripts/setup.sh full, or "
            f".venv/bin/pip install -e '.[render]'"
        )


def _load(path: Path):
    try:
        return load(path)
    except ScenarioError as err:
        _fail(str(err))


@app.command()
def fly(
    scenario: ScenarioArg,
    out: Annotated[Path, typer.Option("--out", help="Output folder")] = Path("out/flight"),
    glb: Annotated[bool, typer.Option("--glb", help="Also write flight.glb")] = False,
) -> None:
    """Simulate SCENARIO; write trajectory.csv, summary.json and trajectory.png into OUT."""
    from .core.energy import UnflyableError
    from .core.flight import FlightError
    from .core.flight import fly as run
    from .export import flightdir
    from .export.atomic import atomic_dir

    scn = _load(scenario)
    if glb:
        _need_gltf("--glb")
    t_wall = time.perf_counter()
    ahead = _preflight(scenario, scn)
    from .core.record import compiled_for

    if not compiled_for(scn):
        console.print(
            "[green]note:[/] the kernel is compiled before its first flight after an install or "
            "an update, once (1-2 minutes; `birdflight compile` compiles all of it ahead)",
            highlight=False,
            soft_wrap=True,
        )
    failed: FlightError | None = None
    with _progress(TextColumn("{task.completed:.1f}/{task.total:.1f} s")) as bar:
        task = bar.add_task(f"simulating {escape(scn.name)}", total=scn.simulation.duration)
        try:
            # Without a terminal there is no bar to feed: one kernel call, no chunking (the
            # flight is the same bit for bit either way: the kernel counts time in steps).
            feed = (lambda done: bar.update(task, completed=done)) if console.is_terminal else None
            flight = run(scn, progress=feed)
        except FlightError as err:
            failed, flight = err, err.flight
        except UnflyableError as err:
            _fail(f"{scenario}: {err}")
    if len(flight.t) < 2:  # nothing flown to write
        if failed is not None:
            _fail(f"{scenario}: {failed}; nothing was flown, so nothing was written", code=1)
        _fail(f"{scenario}: {ended_at_once(scn, flight.end)}; nothing was written")
    try:
        with atomic_dir(out) as stage:
            data = flightdir.write(
                flight,
                stage,
                {
                    "wall_seconds_including_startup": time.perf_counter() - t_wall,
                    "preflight_warnings": ahead,
                },
            )
            if glb:
                from .export import gltf

                gltf.write(stage / "flight.glb", flight)
    except OSError as err:
        _fail(f"cannot write into {out}: {err}", code=1)
    _report(data, out)
    if failed is not None:
        _fail(
            f"{scenario}: {failed}; the flight up to then is in {out} (summary.json: failure)",
            code=1,
        )
    if flight.failure is not None:  # after the course: the flight is kept, the tail is lost
        console.print(
            f"[yellow]warning:[/] {escape(flight.failure.message)}; every target had been dealt "
            "with, so the flight ends there",
            highlight=False,
            soft_wrap=True,
        )


def _preflight(path: Path, scn) -> list[str]:
    """Targets the bird's envelope says it cannot be expected to reach, printed before the
    flight (core.envelope.check_course); the flight is flown all the same."""
    if not scn.targets or scn.control.model == "handcrafted":
        return []
    from .core.energy import UnflyableError
    from .core.envelope import check_course

    notes: list[str] = []  # targets within reach by a spiral under course control
    try:
        warnings = check_course(scn, notes)
    except UnflyableError as err:
        _fail(f"{path}: {err}")
    for note in notes:
        console.print(f"[green]note:[/] {escape(note)}", highlight=False, soft_wrap=True)
    for w in warnings:
        console.print(f"[yellow]warning:[/] {escape(w)}", highlight=False, soft_wrap=True)
    return warnings


@app.command("export")
def export_cmd(
    flight_dir: Annotated[Path, typer.Argument(help="Flight folder written by `birdflight fly`")],
    glb: Annotated[
        bool, typer.Option("--glb", help="Write the skinned, animated bird as glTF binary")
    ] = False,
    out: Annotated[
        Path | None, typer.Option("--out", help="Output file (default FLIGHT_DIR/flight.glb)")
    ] = None,
    fps: Annotated[
        int,
        typer.Option(
            "--fps",
            help="Frame rate of the animations' keys (--glb and --usd): 24, 25, 30 or 50 "
            "(frames/s)",
        ),
    ] = 50,
    usd: Annotated[
        Path | None,
        typer.Option(
            "--usd",
            help="Write the skinned, animated bird (UsdSkel) to this USD file (.usda text, "
            ".usdc or .usd binary)",
        ),
    ] = None,
) -> None:
    """Export the flight in FLIGHT_DIR; --glb writes flight.glb for Blender and web viewers,
    --usd FILE a USD stage (the skinned mesh on its UsdSkel skeleton)."""
    from .export import flightdir
    from .export.atomic import atomic_path

    if not glb and usd is None:
        _fail("nothing to export: pass --glb or --usd FILE")
    if usd is not None and usd.suffix not in (".usda", ".usdc", ".usd"):
        _fail(f"--usd {usd}: the file must end in .usda, .usdc or .usd")
    if fps not in (24, 25, 30, 50):
        _fail(f"--fps {fps}: the frame rate must be 24, 25, 30 or 50 frames/s")
    if glb:
        _need_gltf("export --glb")
    if usd is not None:
        try:
            import pxr  # noqa: F401
        except ImportError as err:
            _fail(
                f"--usd needs the 'usd' extra ({err}): bash scripts/setup.sh full, or "
                f".venv/bin/pip install -e '.[usd]'"
            )
    try:
        flight = flightdir.read(flight_dir)
    except flightdir.FlightDirError as err:
        _fail(str(err))
    if glb:
        from .export import gltf

        target = out if out is not None else flight_dir / "flight.glb"
        try:
            with atomic_path(target) as tmp:
                gltf.write(tmp, flight, fps=fps)
        except OSError as err:
            _fail(f"cannot write {target}: {err}", code=1)
        console.print(f"wrote {target}", highlight=False)
    if usd is not None:
        from .export import usd as usd_export

        try:
            with atomic_path(usd) as tmp:
                usd_export.write(tmp, flight, fps=fps)
        except OSError as err:
            _fail(f"cannot write {usd}: {err}", code=1)
        console.print(f"wrote {usd}", highlight=False)


def _report(data: dict, out: Path) -> None:
    """The summary as a table; every text from the scenario or the flight is escaped, so that
    brackets in a scenario's name are printed, not read as rich markup."""
    table = Table(title=escape(f"{data['scenario']} ({data['model']} model)"), show_header=False)
    table.add_row("duration D", f"{data['duration_s']:.2f} s ({data['steps']} steps)")
    table.add_row(
        "CPU S, S/D",
        f"{data['cpu_seconds'] * 1e3:.2f} ms, {data['cpu_per_simulated_second'] or math.nan:.2e}",
    )
    table.add_row("speed range", f"{data['speed_min_mps']:.2f} - {data['speed_max_mps']:.2f} m/s")
    table.add_row(
        "altitude range", f"{data['altitude_min_m']:.2f} - {data['altitude_max_m']:.2f} m"
    )
    for t in data["targets"]:
        ok = "[green]reached[/]" if t["reached"] else "[red]missed[/]"
        cause = escape(f" ({t['cause']})") if t.get("cause") else ""
        table.add_row(
            escape(f"target P{t['index'] + 1} {tuple(t['position_m'])}"),
            f"{ok}, closest {t['closest_distance_m']:.2f} m at {t['closest_time_s']:.2f} s{cause}",
        )
    table.add_row("ended", escape(data["end"]["what"]))
    if data.get("touchdown"):
        td = data["touchdown"]
        table.add_row("touchdown", escape(f"t = {td['time_s']:.2f} s, {td['what']}"))
    table.add_row("written", escape(str(out)))
    Console().print(table)


@app.command("tunnel")
def tunnel_cmd(
    scenario: ScenarioArg,
    speed: Annotated[float, typer.Option(help="Freestream speed (m/s)")] = 10.0,
    body_angle_deg: Annotated[float, typer.Option(help="Body angle (deg)")] = 5.0,
    climb_angle_deg: Annotated[
        float, typer.Option(help="Climb angle of the freestream (deg)")
    ] = 0.0,
    cycles: Annotated[int, typer.Option(help="Wingbeats to sample")] = 3,
    out: Annotated[
        Path | None, typer.Option("--out", help="Write tunnel.csv (and tunnel.png) here")
    ] = None,
    lateral: Annotated[
        bool,
        typer.Option(
            "--lateral",
            help="The bird in 3-D: side force, roll and yaw moments per sideslip, body rate "
            "and one-sided wing offset",
        ),
    ] = False,
) -> None:
    """Hold the bird at a fixed speed and attitude; print force and moment means over the beat."""
    from .core.tunnel import lateral_tunnel, tunnel

    scn = _load(scenario)
    if not (math.isfinite(speed) and speed > 0):
        _fail(f"--speed = {speed} m/s: must be a positive number of m/s")
    if cycles < 1:
        _fail(f"--cycles = {cycles}: must be at least 1")
    if lateral:
        rows = lateral_tunnel(scn, speed, math.radians(body_angle_deg))
        table = Table(
            title=escape(
                f"3-D wind tunnel: {scn.name}, {speed:g} m/s, body {body_angle_deg:g} deg, "
                f"{scn.phases[0].mode}; beat means about the cg, body frame"
            )
        )
        for col in ("input", "value", "side force (N)", "roll (N m)", "yaw (N m)", "d pitch (N m)"):
            table.add_column(col, justify="left" if col == "input" else "right")
        for r in rows:
            v = math.degrees(r.value) if r.unit == "deg" else r.value
            table.add_row(
                r.name, f"{v:g} {r.unit}", f"{r.side:.3f}", f"{r.roll:.3f}", f"{r.yaw:.3f}",
                f"{r.pitch:.3f}",
            )  # fmt: skip
        table.caption = (
            "side force along body z (right); roll right wing down, yaw nose left positive"
        )
        Console().print(table)
        return
    res = tunnel(
        scn, speed, math.radians(body_angle_deg), cycles, climb_angle=math.radians(climb_angle_deg)
    )
    means = res.means()
    table = Table(
        title=escape(
            f"wind tunnel: {scn.name}, {speed:g} m/s, body {body_angle_deg:g} deg, {cycles} cycles"
        )
    )
    table.add_column("quantity")
    table.add_column("cycle mean", justify="right")
    table.add_column("downstroke", justify="right")
    table.add_column("upstroke", justify="right")
    table.add_row(
        "thrust (N)",
        f"{means['thrust_N']:.2f}",
        f"{means['thrust_downstroke_N']:.2f}",
        f"{means['thrust_upstroke_N']:.2f}",
    )
    table.add_row(
        "normal force (N)",
        f"{means['normal_N']:.2f}",
        f"{means['normal_downstroke_N']:.2f}",
        f"{means['normal_upstroke_N']:.2f}",
    )
    table.add_row("pitching moment (N m)", f"{means['moment_Nm']:.3f}", "", "")
    weight = scn.bird.mass * scn.atmosphere.gravity
    table.caption = f"weight {weight:.1f} N; normal/weight {means['normal_N'] / weight:.2f}"
    Console().print(table)
    from .core.performance import reduced_frequency, strouhal, tip_excursion

    k = reduced_frequency(scn, speed)
    amp = tip_excursion(
        scn, res.angles, math.radians(body_angle_deg), math.radians(climb_angle_deg)
    )
    for line in (
        f"reduced frequency k = pi f c_mean / U = {k:.3f} "
        f"(f {scn.beat.frequency:g} Hz, c_mean {scn.wing.mean_chord:g} m)",
        f"Strouhal number St = f A / U = {strouhal(scn, speed, amp):.3f} "
        f"(A = {amp:.3f} m: the wing tip's peak-to-peak excursion normal to the freestream)",
    ):
        Console().print(escape(line), highlight=False, soft_wrap=True)
    if out is not None:
        from .export.atomic import atomic_path
        from .export.plots import tunnel_png
        from .export.tables import tunnel_csv

        out.mkdir(parents=True, exist_ok=True)
        with atomic_path(out / "tunnel.csv") as p:
            tunnel_csv(res, p)
        with atomic_path(out / "tunnel.png") as p:
            tunnel_png(res, p, scn.name)
        console.print(f"wrote {out / 'tunnel.csv'} and {out / 'tunnel.png'}")


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="Report folder")] = Path("out/reproduce"),
    video: Annotated[
        bool, typer.Option("--video/--no-video", help="Render each flight's video and filmstrip")
    ] = True,
    repeats: Annotated[int, typer.Option(help="Timed repeats for Table 2 (the best is kept)")] = 5,
) -> None:
    """Run the paper's three eagle sequences; write OUT/report.html beside the paper's results.

    Exits 1 when a check of the report fails (the report is written all the same)."""
    from .export.report import reproduce as run

    if video:
        from .export.video import RenderError, check_backends

        try:
            check_backends()
        except RenderError as err:
            _fail(f"{err}; or pass --no-video")
    try:
        page = run(
            out,
            log=lambda msg: console.print(escape(msg), highlight=False),
            render_video=video,
            repeats=repeats,
        )
    except OSError as err:
        _fail(f"cannot write the report into {out}: {err}", code=1)
    import json

    failed = json.loads((page.parent / "report.json").read_text())["failed"]
    if failed:  # a check that fails is a result the paper's model did not reproduce here
        _fail(f"{failed} check(s) of the reproduction failed; see {page}", code=1)


@app.command("reach")
def reach_cmd(
    scenario: ScenarioArg,
    out: Annotated[Path | None, typer.Option("--out", help="Write reach.png here")] = None,
) -> None:
    """The bird's flight envelope (a model of what energy control can fly) and whether each
    target of SCENARIO lies within it."""
    from .core import envelope as E

    scn = _load(scenario)
    try:
        env = E.envelope(scn)
    except ValueError as err:  # a bird that cannot hold level flight at any speed
        _fail(f"{scenario}: {err}", code=1)
    three = scn.control.lateral == "course"  # judged in 3-D along the ground track
    course = None  # ... the track course control flies, circles included
    if three:
        from .core.spiral import plan

        course = plan(scn, env.control, E.steady_angle)
    legs = E.course_3d(scn, env, course) if three else E.course(scn, env)
    deg = math.degrees
    cell = lambda x, f: "-" if not math.isfinite(x) else f.format(x)  # noqa: E731
    table = Table(title=escape(f"flight envelope: {scn.name} (model, still air; angles in deg)"))
    for col in (
        "m/s",
        "climb",
        "glide",
        "braked",
        "effort",
        "power W",
        "pull-up m",
        "push-over m",
    ):
        table.add_column(col, justify="right")
    for i, v in enumerate(env.speeds):
        table.add_row(
            f"{v:.1f}",
            cell(deg(env.climb[i]), "{:.1f}"),
            cell(deg(env.glide[i]), "{:.1f}"),
            cell(deg(env.braked[i]), "{:.1f}"),
            cell(env.level_effort[i], "{:.2f}"),
            cell(env.level_power[i], "{:.0f}"),
            cell(env.pull_up[i], "{:.1f}"),
            cell(env.push_over[i], "{:.1f}"),
        )
    table.caption = (
        "climb: steepest sustained (full beat); glide: wings held (effort 0); braked: steepest "
        "descent that holds the speed (full brake); effort, power: level flight (beat mean); "
        "tightest pull-up and push-over radius from level flight; -: none at that speed"
    )
    shown = Console()
    shown.print(table)
    top = " or more (the table's top speed)" if env.level_open_ended else ""
    for line in (
        f"level flight: {env.min_level_speed:.1f} to {env.max_level_speed:.1f} m/s{top}",
        f"least power: {env.min_power_speed:.1f} m/s",
        f"controller's band: floor {env.floor_speed:.1f}, cruise {env.cruise_speed:.1f}, "
        f"top {env.top_speed:.1f} m/s",
        f"steepest sustained climb: {deg(env.best_climb):.1f} deg at "
        f"{env.best_climb_speed:.1f} m/s",
        f"shallowest glide: {deg(env.best_glide):.1f} deg at {env.best_glide_speed:.1f} m/s",
    ):
        shown.print(escape(line), highlight=False)
    if not legs:
        shown.print("no targets")
    how = (
        "as energy control flies"
        if scn.control.search == "energy"
        else "on the model's fastest or slowest schedule: this search does not control speed"
    )
    for leg in legs:
        x, y = leg.target
        at = scn.target_points[leg.index] if three else (x, y)
        head = f"P{leg.index + 1} ({', '.join(f'{c:g}' for c in at)}) m: "
        if leg.reachable:
            # Under course control a target may be within reach by a spiral: the cause says so.
            spiral = f" {leg.cause}" if leg.cause else ""
            shown.print(
                escape(
                    f"{head}within reach (about {leg.speed_end:.1f} m/s there, "
                    f"{leg.time_end:.1f} s after the start, {how}){spiral}"
                ),
                style="green",
                highlight=False,
                soft_wrap=bool(spiral),
            )
        else:
            shown.print(
                escape(f"{head}{leg.verdict}: {leg.cause}"),
                style="red" if leg.verdict == "out of reach" else "yellow",
                highlight=False,
                soft_wrap=True,
            )
    if out is not None:
        from .export.atomic import atomic_path
        from .export.plots import envelope_png

        try:
            out.mkdir(parents=True, exist_ok=True)
            with atomic_path(out / "reach.png") as p:
                envelope_png(env, legs, E.reach_region(scn, env), scn, p, course)
        except OSError as err:
            _fail(f"cannot write into {out}: {err}", code=1)
        console.print(f"wrote {out / 'reach.png'}")


@app.command("performance")
def performance_cmd(
    scenario: ScenarioArg,
    out: Annotated[Path, typer.Option("--out", help="Output folder")] = Path("out/performance"),
) -> None:
    """The bird's glide polar and flapping power curve from the trimmed model; write
    glide_polar.csv, power_curve.csv, performance.png and performance.json into OUT."""
    from .core.performance import UnflyableBirdError, performance
    from .export import performance as export
    from .export.atomic import atomic_dir

    scn = _load(scenario)
    try:
        perf = performance(scn)
    except UnflyableBirdError as err:
        _fail(f"{scenario}: {err}; nothing was written", code=1)
    try:
        with atomic_dir(out) as stage:
            export.write(perf, stage)
    except OSError as err:
        _fail(f"cannot write into {out}: {err}", code=1)
    h = perf.headline()
    deg = math.degrees
    fmt = lambda x, f: "-" if x is None else f.format(x)  # noqa: E731
    edge = lambda flag: " (at the end of the range searched)" if flag else ""  # noqa: E731
    table = Table(
        title=escape(f"performance: {scn.name} (sea level, {perf.rho:g} kg/m^3)"),
        show_header=False,
    )
    table.add_row(
        "best glide ratio L/D",
        f"{h['best_glide_ratio']:.2f} at {h['best_glide_speed_mps']:.1f} m/s"
        + edge(h["best_glide_at_edge"]),
    )
    table.add_row(
        "least sink",
        f"{h['min_sink_mps']:.2f} m/s at {h['min_sink_speed_mps']:.1f} m/s"
        + edge(h["min_sink_at_edge"]),
    )
    table.add_row(
        "least glide angle",
        f"{deg(h['min_glide_angle_rad']):.2f} deg; within 1 deg of it from "  # type: ignore[arg-type]
        f"{h['flat_glide_from_mps']:.1f} to {h['flat_glide_to_mps']:.1f} m/s",
    )
    table.add_row("slowest steady glide", f"{h['least_glide_speed_mps']:.1f} m/s")
    table.add_row(
        "level flapping flight",
        f"{fmt(h['level_from_mps'], '{:.1f}')} to {fmt(h['level_to_mps'], '{:.1f}')} m/s"
        + (" or more (the top speed searched)" if perf.power.ok[-1] else ""),
    )
    table.add_row(
        "minimum-power speed V_mp",
        f"{fmt(h['v_mp_mps'], '{:.1f}')} m/s ({fmt(h['p_mp_W'], '{:.3g}')} W)"
        + edge(h["v_mp_at_edge"]),
    )
    table.add_row(
        "maximum-range speed V_mr",
        f"{fmt(h['v_mr_mps'], '{:.1f}')} m/s ({fmt(h['p_mr_W'], '{:.3g}')} W)"
        + edge(h["v_mr_at_edge"]),
    )
    for pen in (perf.pennycuick, perf.pennycuick_1989):
        table.add_row(
            f"Pennycuick, C_Db {pen.body_drag_coefficient:g}",
            f"V_mp {pen.v_mp:.1f} m/s ({float(pen.power(pen.v_mp)):.3g} W), "
            f"V_mr {pen.v_mr:.1f} m/s",
        )
    dc = perf.drag_area
    table.add_row(
        "the same, model's drag",
        f"V_mp {dc.v_mp:.1f} m/s, V_mr {dc.v_mr:.1f} m/s (k = 1/e = {dc.k:.2f}, zero-lift "
        f"drag area {dc.body_area * 1e4:.3g} cm^2 as parasite, no constant profile power)",
    )
    table.add_row(
        "wingbeat frequency",
        f"{perf.frequency:.2f} Hz; Pennycuick 1996: {perf.frequency_pennycuick:.2f} Hz "
        f"(ratio {perf.frequency / perf.frequency_pennycuick:.2f})",
    )
    table.caption = escape(
        f"glide in {perf.glide.pose}; power: beat-mean aerodynamic power of the level "
        "trim; Pennycuick's method: docs/performance.md"
    )
    Console().print(table)
    console.print(
        f"wrote {out}: glide_polar.csv, power_curve.csv, performance.png, performance.json"
    )


@app.command()
def bench(
    birds: Annotated[int, typer.Option(help="Batch size for the throughput figure")] = 10_000,
    repeats: Annotated[int, typer.Option(help="Timed repeats per figure (the best is kept)")] = 5,
) -> None:
    """S/D of the paper's sequences next to Table 2, and bird-steps per second."""
    from .bench import run_bench

    run_bench(birds=birds, repeats=repeats, console=Console())


@app.command("compile")
def compile_cmd(
    jobs: Annotated[
        int | None,
        typer.Option(min=1, help="Processes compiling side by side [default: the cores]"),
    ] = None,
) -> None:
    """Compile the kernel into Numba's on-disk cache ahead of the first flight.

    On a fresh install the first flight of each kind (planar, 3-D, the held wind-tunnel
    bird) compiles its kernel, one to two minutes each; this compiles all of them, several at
    once.  A part already in the cache takes a second."""
    import concurrent.futures
    import multiprocessing
    import os

    from .core.record import COMPILE_PARTS, compile_part

    n = min(jobs or os.cpu_count() or 1, len(COMPILE_PARTS))
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no forked compiler state
    with concurrent.futures.ProcessPoolExecutor(n, mp_context=ctx) as pool:
        futures = {pool.submit(compile_part, name): name for name in COMPILE_PARTS}
        failed = []
        for f in concurrent.futures.as_completed(futures):
            name = futures[f]
            try:
                console.print(f"{name}: {f.result():.1f} s", highlight=False)
            except Exception as err:  # a compiler error: name the part and go on with the rest
                failed.append(name)
                console.print(f"[bold red]error:[/] {name}: {escape(repr(err))}", highlight=False)
    if failed:
        _fail(f"the kernel parts {', '.join(failed)} did not compile", code=1)
    console.print(
        f"kernel compiled: {len(COMPILE_PARTS)} parts, {n} at a time, "
        f"{time.perf_counter() - t0:.1f} s",
        highlight=False,
    )


FlightDirArg = Annotated[Path, typer.Argument(help="Flight folder written by `birdflight fly`")]


def _read_flight(flight_dir: Path):
    from .export.flightdir import FlightDirError, read

    try:
        return read(flight_dir)
    except FlightDirError as err:
        _fail(str(err))


@app.command("plot")
def plot_cmd(
    flight_dir: FlightDirArg,
    out: Annotated[
        Path | None, typer.Option("--out", help="Output folder (default FLIGHT_DIR)")
    ] = None,
) -> None:
    """Write trajectory.png, wing_angles.png, forces.png and motion.png of FLIGHT_DIR."""
    flight = _read_flight(flight_dir)
    from .export.plots import write_all

    target = out if out is not None else flight_dir
    try:
        written = write_all(flight, target)
    except OSError as err:
        _fail(f"cannot write the plots into {target}: {err}", code=1)
    console.print("wrote " + ", ".join(str(p) for p in written), highlight=False)


@app.command("render")
def render_cmd(
    flight_dir: FlightDirArg,
    gif: Annotated[bool, typer.Option("--gif", help="Also write a small flight.gif")] = False,
    fps: Annotated[
        float | None,
        typer.Option("--fps", help="Video frame rate (default 1/dt: every step a frame)"),
    ] = None,
    camera: Annotated[
        str,
        typer.Option("--camera", help="Camera preset: follow, side, chase, orbit or observer"),
    ] = "follow",
    size: Annotated[
        str, typer.Option("--size", help="Video size WIDTHxHEIGHT in pixels, e.g. 1920x1080")
    ] = "1280x720",
    trail: Annotated[bool, typer.Option(help="Draw the path flown so far")] = True,
    targets: Annotated[bool, typer.Option(help="Draw the scenario's targets")] = True,
    shadow: Annotated[bool, typer.Option(help="Draw the bird's shadow on the ground")] = True,
    antialias: Annotated[
        str,
        typer.Option(
            "--antialias",
            help="Edge smoothing: edges (the bird's and the horizon's, fast), fxaa (the whole "
            "picture, slow in software rendering) or none",
        ),
    ] = "edges",
) -> None:
    """Render FLIGHT_DIR/flight.mp4 (H.264, real time) and filmstrip.png, headless."""
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        _fail(f"--fps = {fps}: must be a positive number of frames per second")
    from .export.video import (
        RenderError,
        check_antialias,
        check_camera,
        frame_steps,
        parse_size,
        render,
    )

    try:
        check_camera(camera)
        check_antialias(antialias)
        pixels = parse_size(size)
    except ValueError as err:
        _fail(str(err))
    flight = _read_flight(flight_dir)

    frames = len(frame_steps(flight, fps)[0])
    with _progress(
        TextColumn("{task.completed}/{task.total} frames"), TextColumn("{task.fields[rate]}")
    ) as bar:
        task = bar.add_task(f"rendering {escape(flight.scenario.name)}", total=frames, rate="")
        t0 = time.perf_counter()

        def progress(done: int, total: int) -> None:
            rate = done / max(time.perf_counter() - t0, 1e-9)
            bar.update(task, completed=done, total=total, rate=f"{rate:.1f} frames/s")

        try:
            stats = render(
                flight,
                flight_dir,
                fps=fps,
                gif=gif,
                progress=progress,
                camera=camera,
                size=pixels,
                trail=trail,
                targets=targets,
                shadow=shadow,
                antialias=antialias,
            )
        except RenderError as err:
            _fail(str(err), code=1)
        except OSError as err:
            _fail(f"cannot write the video into {flight_dir}: {err}", code=1)
    console.print(
        f"wrote {stats.video} ({stats.frames} frames at {stats.fps:g} fps) in "
        f"{stats.seconds:.1f} s: {stats.frames_per_second:.1f} frames/s "
        f"(+{stats.setup_seconds:.1f} s set-up); {stats.filmstrip}"
        + (f"; {stats.gif}" if stats.gif else ""),
        highlight=False,
    )


@app.command()
def studio(
    scenario: Annotated[
        Path | None, typer.Argument(help="Scenario TOML file to start with (default: defaults)")
    ] = None,
    port: Annotated[
        int | None, typer.Option(help="Port on 127.0.0.1 (default 8765, or a free one if taken)")
    ] = None,
    root: Annotated[
        list[Path] | None,
        typer.Option(
            help="Folder the page may open and save scenarios in (repeatable; default: "
            "the scenario's folder only, none without a scenario)"
        ),
    ] = None,
    browser: Annotated[bool, typer.Option(help="Open the page in a web browser")] = True,
) -> None:
    """Design a flight in the browser: a local server on 127.0.0.1 and its page."""
    try:
        from .studio.server import serve
    except ImportError as err:
        _fail(
            f"the studio needs the 'studio' extra ({err}): bash scripts/setup.sh full, or "
            f".venv/bin/pip install -e '.[studio]'"
        )
    if scenario is not None:
        _load(scenario)  # a bad file fails here, with the usual message
    try:
        serve(
            scenario,
            port=port,
            roots=root or None,
            open_browser=browser,
            announce=lambda url: console.print(  # one line: the link with its token, whole
                f"birdflight studio at {url} (Ctrl+C stops it)", soft_wrap=True, highlight=False
            ),
        )
    except (OSError, ValueError) as err:
        _fail(f"cannot start the studio: {err}")


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())  # type: ignore[func-returns-value]
