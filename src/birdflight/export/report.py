"""``birdflight reproduce``: the paper's results beside the project's, as checks that can fail.

Every claim of the paper that a flight can test is a ``Check``: what the paper says (its
number, or its words paraphrased, with the figure, table or section), what we measured (a
number), the criterion that decides, and whether it passed.  ``checks(flights)`` computes them
from the three flights alone (no video), so tests can run them; ``reproduce`` flies the three
eagle sequences, renders them (Figs 8-10), draws Fig. 11, times Table 2 on this machine (shown
as context only: a CPU time on other hardware says nothing about the physics) and writes
``report.html`` and ``report.json``.
"""

from __future__ import annotations

import html
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..bench import PAPER_TABLE2, SCENARIOS, scenario_dir, time_model
from ..core import kernel as K
from ..core.flight import Flight, FlightError, fly
from ..core.params import Scenario
from ..scenario import load
from . import flightdir
from .atomic import atomic_dir, atomic_path

FIGURE = {"handcrafted": "Fig. 8", "moment": "Fig. 9", "sweep": "Fig. 10"}
Log = Callable[[str], None]
Flights = dict[str, Flight | None]

#: The paper's targets P1-P4 (Sect. 8, drawn in Fig. 11), metres (X, Y); the bird flies toward -X.
PAPER_TARGETS = ((-45.0, 30.0), (-70.0, 45.0), (-95.0, 45.0), (-110.0, 40.0))
#: A target counts as passed within this distance (the shipped scenarios' target_radius).
TARGET_RADIUS = 2.0


def _deg(x: float) -> float:
    return math.degrees(x)


#: The paper's Table 1: (parameter, paper's value, unit, the value a scenario flies in that unit).
TABLE1: tuple[tuple[str, float, str, Callable[[Scenario], float]], ...] = (
    ("sea-level temperature", 300.0, "K", lambda s: s.atmosphere.sea_level_temperature),
    ("sea-level density", 1.23, "kg/m^3", lambda s: s.atmosphere.sea_level_density),
    ("polytropic exponent", 1.235, "", lambda s: s.atmosphere.polytropic_exponent),
    ("time step", 0.02, "s", lambda s: s.simulation.dt),
    ("mass", 8.5, "kg", lambda s: s.bird.mass),
    ("gravity", 9.81, "m/s^2", lambda s: s.atmosphere.gravity),
    ("initial altitude", 0.0, "m", lambda s: s.initial.position[1]),
    ("beat frequency", 2.4, "Hz", lambda s: s.beat.frequency),
    ("taper ratio, secondaries", 0.9, "", lambda s: s.wing.taper_secondaries),
    ("taper ratio, primaries (max)", 0.3, "", lambda s: s.wing.taper_primaries),
    ("mean chord", 0.4, "m", lambda s: s.wing.mean_chord),
    ("semispan, secondaries", 0.4, "m", lambda s: s.wing.semispan_secondaries),
    ("semispan, primaries", 0.7, "m", lambda s: s.wing.semispan_primaries),
    ("twist, secondaries, down", 0.0, "deg", lambda s: _deg(s.beat.twist_secondaries_down)),
    ("twist, secondaries, up", -3.0, "deg", lambda s: _deg(s.beat.twist_secondaries_up)),
    ("twist, primaries, down", 6.0, "deg", lambda s: _deg(s.beat.twist_primaries_down)),
    ("twist, primaries, up", -9.0, "deg", lambda s: _deg(s.beat.twist_primaries_up)),
    ("dihedral, secondaries", 55.0, "deg", lambda s: _deg(s.beat.dihedral_secondaries_init)),
    ("dihedral, primaries", 0.0, "deg", lambda s: _deg(s.beat.dihedral_primaries_init)),
    ("sweep, secondaries", 20.0, "deg", lambda s: _deg(s.beat.sweep_secondaries_init)),
    ("sweep, primaries", 0.0, "deg", lambda s: _deg(s.beat.sweep_primaries_init)),
    ("flap amplitude, secondaries", 45.0, "deg", lambda s: _deg(s.beat.flap_amplitude_secondaries)),
    ("flap amplitude, primaries", 40.0, "deg", lambda s: _deg(s.beat.flap_amplitude_primaries)),
    (
        "sweep amplitude, secondaries",
        20.0,
        "deg",
        lambda s: _deg(s.beat.sweep_amplitude_secondaries),
    ),
    ("sweep amplitude, primaries", 30.0, "deg", lambda s: _deg(s.beat.sweep_amplitude_primaries)),
    ("flap-lag phase", 0.0, "deg", lambda s: _deg(s.beat.flap_lag_phase)),
    ("lead-lag phase", 10.0, "deg", lambda s: _deg(s.beat.lag_phase_primaries)),
    ("time to change the twist", 0.05, "s", lambda s: s.beat.twist_change_time),
    ("sections, secondaries (Sect. 8)", 5, "", lambda s: s.wing.sections_secondaries),
    ("sections, primaries (Sect. 8)", 10, "", lambda s: s.wing.sections_primaries),
)
#: Rows of Table 1 the scenarios depart from on purpose (docs/model.md, "Scenarios"), and why.
TABLE1_DEPARTURES = {
    "initial altitude": "each sequence starts in the air (a perch, or the middle of the region "
    "of starts that pass the targets), so that the dive stays above the ground",
}


@dataclass(frozen=True)
class Check:
    """One claim of the paper put to a measurement.

    ``passed`` is None when it could not be measured (a flight is missing); ``value`` the
    headline number of ``measured``.
    """

    name: str
    source: str  # where the paper says it: figure, table or section
    paper: str  # what the paper says, in our words, with its number
    measured: str  # what our flights give, with numbers
    criterion: str  # what decides, explicitly
    passed: bool | None
    value: float | None = None


def _missing(name: str, source: str, paper: str, criterion: str, what: str) -> Check:
    return Check(name, source, paper, f"not measured: {what}", criterion, None)


# --- geometry, measured from the record ----------------------------------------------------


def closest_approach(f: Flight, target: tuple[float, float]) -> float:
    """Closest distance of the flight's path (straight between records) to ``target``, m.

    Measured from the record itself, not taken from the flight's own target reports, so a
    report that disagrees with the path cannot pass a check."""
    px, py = target
    x, y = f.x, f.y
    if len(x) < 2:
        return float(np.hypot(x - px, y - py).min())
    dx, dy = np.diff(x), np.diff(y)
    seg2 = dx * dx + dy * dy
    u = np.clip(((px - x[:-1]) * dx + (py - y[:-1]) * dy) / np.where(seg2 > 0, seg2, 1.0), 0, 1)
    return float(np.hypot(x[:-1] + u * dx - px, y[:-1] + u * dy - py).min())


def _height_gap(a: Flight, b: Flight, x0: float, x1: float, n: int) -> float:
    """Largest height difference between two paths over X from x0 to x1 (each path taken as a
    function of X, which both are while they fly one way)."""
    xs = np.linspace(x0, x1, n)

    def at(f: Flight) -> np.ndarray:
        order = np.argsort(f.x)
        return np.interp(xs, f.x[order], f.y[order])

    return float(np.abs(at(a) - at(b)).max())


def _flapping_strokes(f: Flight) -> tuple[float, float]:
    flapping = f.diag(K.D_FLAP) > 0.99
    ay, stroke = f.diag(K.D_AY), f.diag(K.D_STROKE)
    down, up = flapping & (stroke == 1), flapping & (stroke == 2)
    if not down.any() or not up.any():
        return math.nan, math.nan
    return float(ay[down].mean()), float(ay[up].mean())


# --- the checks ----------------------------------------------------------------------------


def check_table1(flights: Flights) -> Check:
    name, src = "Table 1 values flown", "Table 1"
    paper = (
        f"a juvenile golden eagle: {len(TABLE1) - 2} values (mass 8.5 kg, beat 2.4 Hz, ...) and "
        "5 + 10 wing sections (Sect. 8)"
    )
    crit = (
        "every row equal (to 1e-9) in every scenario flown, except the documented departures: "
        + ", ".join(TABLE1_DEPARTURES)
    )
    have = {m: f for m, f in flights.items() if f is not None}
    if not have:
        return _missing(name, src, paper, crit, "no flight")
    wrong = []
    for label, value, unit, get in TABLE1:
        if label in TABLE1_DEPARTURES:
            continue
        for model, f in have.items():
            got = float(get(f.scenario))
            if abs(got - value) > 1e-9:
                wrong.append(f"{model}: {label} {got:g} {unit} (paper {value:g})")
    n = len(TABLE1) - len(TABLE1_DEPARTURES)
    measured = f"{n * len(have) - len(wrong)} of {n * len(have)} values equal" + (
        "; " + "; ".join(wrong) if wrong else ""
    )
    return Check(name, src, paper, measured, crit, not wrong, float(len(wrong)))


def check_targets(flights: Flights) -> Check:
    name, src = "the paper's targets", "Sect. 8, Fig. 11"
    paper = "P1 (-45, 30), P2 (-70, 45), P3 (-95, 45), P4 (-110, 40) m, flying toward -X"
    crit = "the moment and sweep scenarios steer to exactly these four points, toward -X"
    parts, ok = [], True
    for model in ("moment", "sweep"):
        f = flights.get(model)
        if f is None:
            return _missing(name, src, paper, crit, f"no {model} flight")
        tg = [tuple(map(float, t)) for t in f.scenario.targets]
        same = tg == [tuple(t) for t in PAPER_TARGETS] and f.scenario.initial.heading == -1
        ok &= same
        parts.append(
            f"{model}: " + ("the same" if same else f"{tg}, heading {f.scenario.initial.heading}")
        )
    return Check(name, src, paper, "; ".join(parts), crit, ok)


def check_durations(flights: Flights) -> Check:
    name, src = "sequence durations", "Table 2, column D"
    paper = ", ".join(f"{m} {PAPER_TABLE2[m][1]:g} s" for m in SCENARIOS)
    crit = (
        "each flight lasts the paper's D to within one time step (no blow-up, no early end), "
        "or flies on past it to a touchdown (the landing of core/landing.py)"
    )
    parts, ok = [], True
    for model in SCENARIOS:
        f = flights.get(model)
        if f is None:
            return _missing(name, src, paper, crit, f"no {model} flight")
        d, dt = f.duration, f.scenario.simulation.dt
        paper_d = PAPER_TABLE2[model][1]
        touchdown = f.end in ("landed", "ground", "perch crash")
        ok &= abs(d - paper_d) <= dt + 1e-9 or (touchdown and d >= paper_d - dt - 1e-9)
        parts.append(f"{model} {d:.2f} s" + (f" (to its touchdown: {f.end})" if touchdown else ""))
    return Check(name, src, paper, ", ".join(parts), crit, ok)


def check_undulation(flights: Flights) -> Check:
    name, src = "undulation while flapping", "Sect. 8 (discussion of the results)"
    paper = (
        "the bird rises in the downstroke and sinks in the upstroke, seen in all three "
        "approaches (clearest at low frequency and speed)"
    )
    crit = (
        "in every flight's flapping phase the mean vertical acceleration is > 0 over "
        "downstrokes and < 0 over upstrokes"
    )
    parts, ok, worst = [], True, math.inf
    for model in SCENARIOS:
        f = flights.get(model)
        if f is None:
            return _missing(name, src, paper, crit, f"no {model} flight")
        down, up = _flapping_strokes(f)
        ok &= bool(down > 0 > up)
        worst = min(worst, down, -up)
        parts.append(f"{model} {down:+.2f} / {up:+.2f} m/s^2")
    return Check(name, src, paper, "downstroke / upstroke: " + ", ".join(parts), crit, ok, worst)


def check_pitch_oscillation(flights: Flights) -> Check:
    name, src = "moment model: pitching oscillation", "Sect. 8 (Fig. 9)"
    paper = "the servo's moment makes the body pitch back and forth about the cg as it steers"
    crit = (
        "the body angle, averaged over each wingbeat (so the beat itself does not count), "
        "has at least 4 turning points and swings through at least 10 deg"
    )
    f = flights.get("moment")
    if f is None:
        return _missing(name, src, paper, crit, "no moment flight")
    period = 1.0 / f.scenario.beat.frequency
    n = max(1, int(round(period / f.scenario.simulation.dt)))
    th = np.degrees(np.convolve(f.body_angle, np.ones(n) / n, mode="valid"))
    d = np.diff(th)
    turns = int(np.count_nonzero(np.diff(np.sign(d[np.abs(d) > 1e-3]))))
    swing = float(th.max() - th.min())
    c = f.scenario.control
    measured = (
        f"{turns} turning points, swing {swing:.1f} deg ({th.min():.1f} to {th.max():.1f}) in "
        f"{f.duration:.1f} s; servo damping ratio {c.moment_kd / (2 * math.sqrt(c.moment_kp)):.2f}"
    )
    return Check(name, src, paper, measured, crit, turns >= 4 and swing >= 10.0, swing)


def check_sweep_changes(flights: Flights) -> Check:
    name, src = "sweep model: sweep changes while steering", "Sect. 8 (Fig. 10, frames 5-7)"
    paper = "the sweep of the secondaries visibly changes as the control steers the bird"
    crit = "the controlled sweep ranges over at least 10 deg while the bird steers to P1-P4"
    f = flights.get("sweep")
    if f is None:
        return _missing(name, src, paper, crit, "no sweep flight")
    steering = f.target >= 0
    zc = np.degrees(f.rec[steering, 1 + K.S_ZC]) if steering.any() else np.zeros(1)
    span = float(zc.max() - zc.min())
    measured = f"ranges over {span:.1f} deg ({zc.min():.1f} to {zc.max():.1f} deg)"
    return Check(name, src, paper, measured, crit, span >= 10.0, span)


def _closest(flights: Flights) -> dict[str, list[float]] | str:
    out = {}
    for model in ("moment", "sweep"):
        f = flights.get(model)
        if f is None:
            return f"no {model} flight"
        out[model] = [closest_approach(f, t) for t in PAPER_TARGETS]
    return out


def check_p1_p3(flights: Flights) -> Check:
    name, src = "P1-P3 followed", "Fig. 11"
    paper = "both models' paths pass the first three targets (the figure gives no distances)"
    crit = f"closest approach of each path to P1, P2 and P3 at most {TARGET_RADIUS:g} m"
    d = _closest(flights)
    if isinstance(d, str):
        return _missing(name, src, paper, crit, d)
    worst = max(max(v[:3]) for v in d.values())
    measured = "; ".join(
        f"{m}: " + " / ".join(f"{x:.2f}" for x in v[:3]) + " m" for m, v in d.items()
    )
    return Check(name, src, paper, measured, crit, worst <= TARGET_RADIUS, worst)


def check_p4(flights: Flights) -> Check:
    name, src = "P4 too close to P3", "Sect. 8 (Fig. 11)"
    paper = (
        "in the paper's example the bird does not properly reach P4: 16 m after P3 it is too "
        "close to manoeuvre to in a planar path"
    )
    crit = (
        f"at least one model passes P1, P2 and P3 within {TARGET_RADIUS:g} m (it steers) and P4 "
        f"farther than {TARGET_RADIUS:g} m"
    )
    d = _closest(flights)
    if isinstance(d, str):
        return _missing(name, src, paper, crit, d)
    misses = [m for m, v in d.items() if max(v[:3]) <= TARGET_RADIUS < v[3]]
    measured = "; ".join(
        f"{m}: P1-P3 within {max(v[:3]):.2f} m, P4 {v[3]:.2f} m" for m, v in d.items()
    )
    far = max(v[3] for v in d.values())
    return Check(
        name,
        src,
        paper,
        measured + f" (missed by: {', '.join(misses) or 'none'})",
        crit,
        bool(misses),
        far,
    )


def check_differ_after_p2(flights: Flights) -> Check:
    name, src = "paths differ after P2", "Sect. 8 (Fig. 11)"
    paper = "the moment and sweep trajectories are quite different after the second target"
    crit = (
        "the largest height gap between the two paths after P2 (to the end of the shorter "
        f"flight) is at least 4 m (twice the {TARGET_RADIUS:g} m target radius) and at least "
        "twice the largest gap from P1 to P2"
    )
    m, s = flights.get("moment"), flights.get("sweep")
    if m is None or s is None:
        return _missing(name, src, paper, crit, "a flight is missing")
    p1, p2 = PAPER_TARGETS[0][0], PAPER_TARGETS[1][0]
    end = max(m.x.min(), s.x.min())  # both fly toward -X
    p4 = PAPER_TARGETS[3][0]
    before = _height_gap(m, s, p1, p2, 50)
    after = _height_gap(m, s, p2, end, 400) if end < p2 else 0.0
    to_p4 = _height_gap(m, s, p2, max(p4, end), 100) if end < p2 else 0.0
    measured = (
        f"largest height gap {before:.1f} m from P1 to P2; after P2 {after:.1f} m (to X = "
        f"{end:.0f} m, where the shorter flight ends), of which {to_p4:.1f} m up to P4 (both "
        "steer through P3)"
    )
    return Check(name, src, paper, measured, crit, after >= 4.0 and after >= 2 * before, after)


def check_smooth_transitions(flights: Flights) -> Check:
    name, src = "smooth through phase transitions", "Sect. 9 (conclusions)"
    paper = "the trajectory stays smooth over the flight phases and the transitions between them"
    crit = (
        "in every flight, the largest jerk (rate of change of the cg's acceleration) within "
        "1 s of a phase change is at most 1.5 times the largest elsewhere (the wingbeat's own)"
    )
    parts, worst = [], 0.0
    ok: bool | None = True
    for model in SCENARIOS:
        f = flights.get(model)
        if f is None:
            return _missing(name, src, paper, crit, f"no {model} flight")
        starts = [p.start for p in f.scenario.phases[1:]]
        v = np.column_stack([f.vx, f.vy])
        jerk = np.linalg.norm(np.diff(v, 2, axis=0), axis=1) / f.scenario.simulation.dt**2
        near = np.zeros(len(jerk), dtype=bool)
        for t0 in starts:
            near |= np.abs(f.t[1:-1] - t0) < 1.0
        if not near.any() or near.all():
            parts.append(f"{model}: no phase change to judge")
            ok = None if ok else ok  # a flight that cannot be judged does not pass
            continue
        ratio = float(jerk[near].max() / jerk[~near].max())
        if ratio > 1.5:
            ok = False
        worst = max(worst, ratio)
        parts.append(
            f"{model} {jerk[near].max():.0f} / {jerk[~near].max():.0f} m/s^3 ({ratio:.2f})"
        )
    return Check(
        name, src, paper, "near a change / elsewhere: " + ", ".join(parts), crit, ok, worst
    )


def check_landing(flights: Flights) -> Check:
    name, src = "landing: large dihedral, high drag", "Fig. 8 (last frames), Sect. 8"
    paper = "the landing phase shows a large dihedral, and its profile drag is raised to about 0.40"
    crit = (
        "in the hand-crafted flight's last second the secondaries' dihedral is at least 30 deg "
        "(against its glide pose) and the landing phase's Cd0 is 0.40"
    )
    f = flights.get("handcrafted")
    if f is None:
        return _missing(name, src, paper, crit, "no hand-crafted flight")
    last = f.t >= f.t[-1] - 1.0
    dihedral = float(np.degrees(f.diag(K.D_BS)[last]).min())
    land = [p for p in f.scenario.phases if p.mode == "land"]
    cd0 = (
        (land[-1].profile_drag if land[-1].profile_drag is not None else 0.40) if land else math.nan
    )
    measured = f"dihedral of the secondaries >= {dihedral:.1f} deg over the last second; landing Cd0 {cd0:.2f}"
    return Check(
        name, src, paper, measured, crit, dihedral >= 30.0 and abs(cd0 - 0.40) < 1e-9, dihedral
    )


def check_speeds(flights: Flights) -> Check:
    name, src = "realistic speeds", "Sect. 9 (conclusions); docs/model.md O5"
    paper = (
        "the trajectory appears physically realistic (the paper gives no speeds; golden eagles "
        "fly at about 8-20 m/s)"
    )
    crit = "every flight's ground speed stays within 5-25 m/s (the project's criterion)"
    parts, ok = [], True
    for model in SCENARIOS:
        f = flights.get(model)
        if f is None:
            return _missing(name, src, paper, crit, f"no {model} flight")
        lo, hi = float(f.speed.min()), float(f.speed.max())
        ok &= 5.0 <= lo and hi <= 25.0
        parts.append(f"{model} {lo:.1f}-{hi:.1f} m/s")
    return Check(name, src, paper, ", ".join(parts), crit, ok)


CHECKS: tuple[Callable[[Flights], Check], ...] = (
    check_table1,
    check_targets,
    check_durations,
    check_undulation,
    check_pitch_oscillation,
    check_sweep_changes,
    check_p1_p3,
    check_p4,
    check_differ_after_p2,
    check_smooth_transitions,
    check_landing,
    check_speeds,
)


def checks(flights: Flights) -> list[Check]:
    """Every check of the paper's claims, from the three flights (keys as in ``SCENARIOS``)."""
    return [c(flights) for c in CHECKS]


def fly_all(log: Log = print) -> tuple[Flights, dict[str, str]]:
    """The three shipped eagle sequences; a flight that blew up is kept up to its failure."""
    flights: Flights = {}
    errors: dict[str, str] = {}
    for model, name in SCENARIOS.items():
        log(f"flying {name}")
        try:
            flights[model] = fly(load(scenario_dir() / name))
        except FlightError as err:
            flights[model], errors[model] = getattr(err, "flight", None), str(err)
            log(f"  {name}: {err}")
    return flights, errors


def _fig11(flights: Flights, path: Path) -> None:
    from . import plots

    plt = plots.plt
    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=120)
    colors = {"moment": "C0", "sweep": "C3"}
    shown = []
    for model, color in colors.items():
        f = flights.get(model)
        if f is not None:
            plots.draw_trajectory(ax, f, label=f"{model} model", color=color, targets=False)
            shown.append(f)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    if shown:
        plots.draw_targets(ax, shown)
        plots.target_legend(ax, loc="lower left")
    ax.set_title(
        "Fig. 11 reproduced: moment and sweep models through P1-P4 (body axis every 0.5 s)"
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def reproduce(
    out: str | Path, log: Log = print, render_video: bool = True, repeats: int = 5
) -> Path:
    """Run the three eagle sequences and write ``out/report.html`` with its images."""
    out = Path(out)
    t_start = time.perf_counter()
    with atomic_dir(out) as stage:
        flights, errors = fly_all(log)
        for model, f in flights.items():
            if f is None:
                continue
            folder = stage / f.scenario.name
            folder.mkdir()
            flightdir.write(f, folder)
            if render_video and model not in errors:
                from . import video

                log(f"rendering {f.scenario.name} (video and filmstrip)")
                video.render(f, folder)
        log("measuring Table 2 (context only)")
        table = {m: time_model(m, repeats) for m in SCENARIOS}
        _fig11(flights, stage / "fig11.png")
        result = checks(flights)
        elapsed = time.perf_counter() - t_start
        page = _html(flights, errors, table, result, render_video, elapsed)
        with atomic_path(stage / "report.html") as p:
            p.write_text(page)
        (stage / "report.json").write_text(
            json.dumps(
                {
                    "checks": [asdict(c) for c in result],
                    "passed": sum(c.passed is True for c in result),
                    "failed": sum(c.passed is False for c in result),
                    "not_measured": sum(c.passed is None for c in result),
                    "table2_context": table,
                    "errors": errors,
                    "seconds": elapsed,
                },
                indent=2,
                default=float,
            )
            + "\n"
        )
    n_ok = sum(c.passed is True for c in result)
    log(f"{n_ok} of {len(result)} checks passed")
    for c in result:
        if c.passed is not True:
            log(f"  {'FAILED' if c.passed is False else 'not measured'}: {c.name}: {c.measured}")
    log(f"wrote {out / 'report.html'} in {time.perf_counter() - t_start:.0f} s")
    return out / "report.html"


def _table1_html(flights: Flights) -> str:
    e = html.escape
    models = [m for m in SCENARIOS if flights.get(m) is not None]
    head = "".join(f"<th>{m}</th>" for m in models)
    rows = []
    for label, value, unit, get in TABLE1:
        cells = []
        for m in models:
            got = float(get(flights[m].scenario))  # type: ignore[union-attr]
            same = abs(got - value) <= 1e-9
            cls = "" if same else (" class=dep" if label in TABLE1_DEPARTURES else " class=bad")
            cells.append(f"<td{cls}>{got:g}</td>")
        note = e(TABLE1_DEPARTURES.get(label, ""))
        rows.append(
            f"<tr><td>{e(label)}</td><td>{value:g}</td><td>{e(unit)}</td>{''.join(cells)}<td>{note}</td></tr>"
        )
    return (
        f"<table><tr><th>Table 1</th><th>paper</th><th>unit</th>{head}<th>departure</th></tr>"
        + "".join(rows)
        + "</table>"
    )


def _html(
    flights: Flights,
    errors: dict[str, str],
    table: dict[str, dict[str, float] | None],
    result: list[Check],
    video: bool,
    elapsed: float,
) -> str:
    e = html.escape
    verdict = {
        True: "<td class=ok>pass</td>",
        False: "<td class=bad>FAIL</td>",
        None: "<td>not measured</td>",
    }
    check_rows = "".join(
        f"<tr><td>{e(c.name)}</td><td>{e(c.source)}</td><td>{e(c.paper)}</td>"
        f"<td>{e(c.measured)}</td><td>{e(c.criterion)}</td>{verdict[c.passed]}</tr>"
        for c in result
    )
    n_ok = sum(c.passed is True for c in result)
    n_bad = sum(c.passed is False for c in result)
    rows = []
    for model, (ps, pd, pr) in PAPER_TABLE2.items():
        r = table.get(model)
        if r is None:
            rows.append(
                f"<tr><td>{model}</td><td>{ps}</td><td>{pd}</td><td>{pr}</td><td colspan=3>not measured</td></tr>"
            )
            continue
        rows.append(
            f"<tr><td>{model}</td><td>{ps}</td><td>{pd}</td><td>{pr}</td><td>{r['S']:.4g}</td>"
            f"<td>{r['D']:.1f}</td><td>{r['S'] / r['D']:.2e}</td></tr>"
        )
    target_rows = []
    for k, (tx, ty) in enumerate(PAPER_TARGETS):
        cells = []
        for model in ("moment", "sweep"):
            f = flights.get(model)
            rep = [r for r in f.targets if r.position == (tx, ty)] if f is not None else []
            step = f" ({rep[0].closest_distance:.2f} m at a step)" if rep else ""
            cells.append(
                "<td>-</td>"
                if f is None
                else f"<td>{closest_approach(f, (tx, ty)):.2f} m{step}</td>"
            )
        target_rows.append(f"<tr><td>P{k + 1}</td><td>({tx:g}, {ty:g})</td>{''.join(cells)}</tr>")
    figs = []
    for model, name in SCENARIOS.items():
        f = flights.get(model)
        stem = name.removesuffix(".toml")
        head = f"<h3>{FIGURE[model]}: {model} model</h3>"
        if model in errors:
            figs.append(f"<p class=bad>{head}The flight failed: {e(errors[model])}</p>")
        if f is None:
            continue
        img = (
            f'<img src="{stem}/filmstrip.png" alt="filmstrip">'
            if video and model not in errors
            else f'<img src="{stem}/trajectory.png" alt="trajectory">'
        )
        links = f'<a href="{stem}/flight.mp4">video</a> · ' if video and model not in errors else ""
        figs.append(
            f"{'' if model in errors else head}{img}<p>{links}<a href='{stem}/trajectory.csv'>trajectory.csv</a> · "
            f"<a href='{stem}/summary.json'>summary.json</a> · {f.duration:.1f} s at "
            f"{f.speed.min():.1f}-{f.speed.max():.1f} m/s</p>"
        )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>birdflight: the paper reproduced</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; color: #222; }}
img {{ max-width: 100%; border: 1px solid #ccc; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 0.3em 0.6em; vertical-align: top; }}
th {{ background: #eee; }} .ok {{ color: #176b1a; font-weight: bold; }} .bad {{ color: #a11; font-weight: bold; }}
.dep {{ color: #8a5a00; }}
</style></head><body>
<h1>The paper reproduced</h1>
<p>Generated by <code>birdflight reproduce</code> in {elapsed:.0f} s on this machine.  Each claim of
the paper that a flight can test is a check below: the paper's number or statement, ours, and the
criterion that decides.  <b>{n_ok} of {len(result)} checks pass, {n_bad} fail.</b></p>
<h2>Checks</h2>
<table><tr><th>check</th><th>where</th><th>the paper</th><th>measured here</th><th>criterion</th><th>verdict</th></tr>{check_rows}</table>
<h2>Targets (Fig. 11): closest approach of each path</h2>
<p>Measured from the recorded path (straight between time steps), and in brackets at the nearest
recorded step (the flight's own report, as in summary.json); the paper gives the targets but no
distances.</p>
<table><tr><th>target</th><th>paper (X, Y)</th><th>moment</th><th>sweep</th></tr>{"".join(target_rows)}</table>
<h2>Figs 8-10: the three sequences</h2>
{"".join(figs)}
<h2>Fig. 11: trajectories through the targets</h2>
<img src="fig11.png" alt="Fig. 11">
<h2>Table 1: the parameters flown</h2>
{_table1_html(flights)}
<h2>Table 2: CPU time S against duration D (context, not a check)</h2>
<p>The paper timed its preprocessing on an SGI Indigo2 (MIPS R4400, 250 MHz, 1999); here S is the
simulation's own CPU time on this machine (best of several runs; start-up and JIT compilation
excluded).  The ratio of the two says how hardware and compilers changed, nothing about whether
the physics is reproduced, so it is shown without a verdict.  D is checked above.</p>
<table><tr><th>model</th><th>paper S (s)</th><th>paper D (s)</th><th>paper S/D</th><th>here S (s)</th><th>here D (s)</th><th>here S/D</th></tr>
{"".join(rows)}</table>
</body></html>
"""
