"""``birdflight reproduce``: the paper's results beside the project's, as one HTML report.

For each of the three eagle sequences it flies the scenario, keeps the flight folder, renders
the filmstrip (Figs 8-10), then draws both steering models on one Fig. 11 plot, measures
Table 2 on this machine and checks each qualitative claim of the paper with a number.
"""

from __future__ import annotations

import html
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..bench import PAPER_TABLE2, SCENARIOS, scenario_dir, time_model
from ..core import kernel as K
from ..core.flight import Flight, FlightError, fly
from ..scenario import load
from . import flightdir
from .atomic import atomic_dir, atomic_path

FIGURE = {"handcrafted": "Fig. 8", "moment": "Fig. 9", "sweep": "Fig. 10"}
Log = Callable[[str], None]


@dataclass
class Claim:
    paper: str
    measured: str
    holds: bool | None  # None: cannot be judged (e.g. the flight failed)


def _downstroke_rise(f: Flight) -> Claim:
    flapping = f.diag(K.D_FLAP) > 0.99
    ay, stroke = f.diag(K.D_AY), f.diag(K.D_STROKE)
    down = float(ay[flapping & (stroke == 1)].mean())
    up = float(ay[flapping & (stroke == 2)].mean())
    return Claim(
        "The bird rises during the downstroke and sinks during the upstroke (undulation).",
        f"{f.scenario.name}: mean vertical acceleration {down:+.2f} m/s^2 over downstrokes, "
        f"{up:+.2f} m/s^2 over upstrokes (flapping phase).",
        down > 0 > up,
    )


def _pitch_oscillation(f: Flight) -> Claim:
    # Average the body angle over each wingbeat so the beat itself does not count as pitching.
    period = 1.0 / f.scenario.beat.frequency
    n = max(1, int(round(period / f.scenario.simulation.dt)))
    th = np.degrees(np.convolve(f.body_angle, np.ones(n) / n, mode="valid"))
    d = np.diff(th)
    extrema = int(np.count_nonzero(np.diff(np.sign(d[np.abs(d) > 1e-3]))))
    return Claim(
        "The moment model shows an oscillatory pitching motion about the cg while it steers.",
        f"beat-averaged body angle swings between {th.min():.1f} and {th.max():.1f} deg with "
        f"{extrema} turning points in {f.duration:.1f} s (PD servo: k_p = "
        f"{f.scenario.control.moment_kp:g}, k_d = {f.scenario.control.moment_kd:g}, damping ratio "
        f"{f.scenario.control.moment_kd / (2 * math.sqrt(f.scenario.control.moment_kp)):.2f}).",
        extrema >= 4 and th.max() - th.min() > 10,
    )


def _sweep_changes(f: Flight) -> Claim:
    steering = f.target >= 0
    zc = np.degrees(f.rec[:, 1 + K.S_ZC][steering]) if steering.any() else np.zeros(1)
    init = math.degrees(f.scenario.beat.sweep_secondaries_init)
    return Claim(
        "In the sweep model the sweep of the secondaries visibly changes while the bird steers.",
        f"the controlled sweep zeta_si ranges over {zc.min():.1f} .. {zc.max():.1f} deg while "
        f"steering (Table 1 value {init:.0f} deg; the beat adds +-{math.degrees(f.scenario.beat.sweep_amplitude_secondaries):.0f} deg on top).",
        float(zc.max() - zc.min()) > 10.0,
    )


def _p4(flights: dict[str, Flight | None]) -> Claim:
    parts, missed = [], []
    for model in ("moment", "sweep"):
        f = flights.get(model)
        if f is None or len(f.targets) < 4:
            parts.append(f"{model}: no flight")
            continue
        r = f.targets[3]
        parts.append(
            f"{model}: {'reached' if r.reached else 'missed'}, closest {r.closest_distance:.2f} m"
        )
        missed.append(not r.reached)
    return Claim(
        "P4 is too close to P3 for a planar path: the bird may not reach it.",
        "; ".join(parts),
        any(missed) if missed else None,
    )


def _differ_after_p2(flights: dict[str, Flight | None]) -> Claim:
    m, s = flights.get("moment"), flights.get("sweep")
    if m is None or s is None:
        return Claim(
            "The two steering models' trajectories differ after P2.", "a flight is missing", None
        )
    tx = [t[0] for t in m.scenario.targets]
    h = m.scenario.initial.heading
    # From P2 on to where the shorter of the two flights ends (the paper's figure runs on
    # past P4), beside P1 -> P2 for scale.
    end = max(m.x.min(), s.x.min()) if h < 0 else min(m.x.max(), s.x.max())

    def gap(a: float, b: float, n: int) -> float:
        xs = np.linspace(a, b, n)
        return float(np.abs(np.interp(xs, *_sorted(m)) - np.interp(xs, *_sorted(s))).max())

    before, to_p4, after = gap(tx[0], tx[1], 30), gap(tx[1], tx[3], 50), gap(tx[1], end, 200)
    return Claim(
        "The moment and sweep trajectories are quite different after the second target.",
        f"largest height difference between the two paths: {before:.1f} m from P1 to P2, "
        f"{to_p4:.1f} m from P2 to P4 (both steer through P3), {after:.1f} m from P2 to the end "
        f"of the shorter flight.",
        bool(after > max(2.0, 2.0 * before)),
    )


def _sorted(f: Flight) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(f.x)
    return f.x[order], f.y[order]


def _smooth_transitions(f: Flight) -> Claim:
    starts = [p.start for p in f.scenario.phases[1:]]
    v = np.column_stack([f.vx, f.vy])
    jerk = np.linalg.norm(np.diff(v, 2, axis=0), axis=1) / f.scenario.simulation.dt**2
    near = np.zeros(len(jerk), dtype=bool)
    for t0 in starts:
        near |= np.abs(f.t[1:-1] - t0) < 1.0
    inside = float(jerk[near].max()) if near.any() else 0.0
    outside = float(jerk[~near].max()) if (~near).any() else 0.0
    return Claim(
        "Trajectories stay smooth through the phase transitions.",
        f"{f.scenario.name}: largest rate of change of acceleration within 1 s of a phase change "
        f"{inside:.0f} m/s^3, elsewhere {outside:.0f} m/s^3 (the wingbeat itself).",
        inside <= 1.5 * outside,
    )


def _fig11(flights: dict[str, Flight | None], path: Path) -> None:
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
    flights: dict[str, Flight | None] = {}
    errors: dict[str, str] = {}
    with atomic_dir(out) as stage:
        for model, name in SCENARIOS.items():
            scn = load(scenario_dir() / name)
            log(f"flying {name}")
            try:
                f = fly(scn)
            except FlightError as err:
                flights[model], errors[model] = None, str(err)
                log(f"  {name}: {err}")
                continue
            flights[model] = f
            folder = stage / scn.name
            folder.mkdir()
            flightdir.write(f, folder)
            if render_video:
                from . import video

                log(f"rendering {scn.name} (video and filmstrip)")
                video.render(f, folder)
        log("measuring Table 2")
        table = {m: time_model(m, repeats) for m in SCENARIOS}
        _fig11(flights, stage / "fig11.png")
        claims: list[Claim] = []
        if flights.get("handcrafted") is not None:
            claims.append(_downstroke_rise(flights["handcrafted"]))  # type: ignore[arg-type]
        if flights.get("moment") is not None:
            claims.append(_pitch_oscillation(flights["moment"]))  # type: ignore[arg-type]
        if flights.get("sweep") is not None:
            claims.append(_sweep_changes(flights["sweep"]))  # type: ignore[arg-type]
        else:
            claims.append(
                Claim(
                    "In the sweep model the sweep of the secondaries visibly changes while the bird steers.",
                    f"no sweep flight: {errors.get('sweep', '?')}",
                    None,
                )
            )
        claims.append(_p4(flights))
        claims.append(_differ_after_p2(flights))
        if flights.get("handcrafted") is not None:
            claims.append(_smooth_transitions(flights["handcrafted"]))  # type: ignore[arg-type]
        elapsed = time.perf_counter() - t_start
        page = _html(flights, errors, table, claims, render_video, elapsed)
        with atomic_path(stage / "report.html") as p:
            p.write_text(page)
        (stage / "report.json").write_text(
            json.dumps(
                {
                    "table2": {m: r for m, r in table.items()},
                    "claims": [c.__dict__ for c in claims],
                    "errors": errors,
                    "seconds": elapsed,
                },
                indent=2,
                default=float,
            )
            + "\n"
        )
    log(f"wrote {out / 'report.html'} in {time.perf_counter() - t_start:.0f} s")
    return out / "report.html"


def _html(
    flights: dict[str, Flight | None],
    errors: dict[str, str],
    table: dict[str, dict[str, float] | None],
    claims: list[Claim],
    video: bool,
    elapsed: float,
) -> str:
    e = html.escape
    rows = []
    for model, (ps, pd, pr) in PAPER_TABLE2.items():
        r = table.get(model)
        if r is None:
            rows.append(
                f"<tr><td>{model}</td><td>{ps}</td><td>{pd}</td><td>{pr}</td><td colspan=4>not measured</td></tr>"
            )
            continue
        ratio = r["S"] / r["D"]
        rows.append(
            f"<tr><td>{model}</td><td>{ps}</td><td>{pd}</td><td>{pr}</td><td>{r['S']:.4g}</td>"
            f"<td>{r['D']:.1f}</td><td>{ratio:.2e}</td><td>{pr / ratio:,.0f}x</td></tr>"
        )
    figs = []
    for model, name in SCENARIOS.items():
        f = flights.get(model)
        stem = name.removesuffix(".toml")
        head = f"<h3>{FIGURE[model]}: {model} model</h3>"
        if f is None:
            figs.append(f"{head}<p class=bad>The flight failed: {e(errors.get(model, '?'))}</p>")
            continue
        reps = "".join(
            f"<li>P{t.index + 1} {t.position}: {'reached' if t.reached else 'missed'}, closest {t.closest_distance:.2f} m at {t.closest_time:.2f} s"
            + (f" ({e(t.cause)})" if t.cause else "")
            + "</li>"
            for t in f.targets
        )
        img = (
            f'<img src="{stem}/filmstrip.png" alt="filmstrip">'
            if video
            else f'<img src="{stem}/trajectory.png" alt="trajectory">'
        )
        links = f'<a href="{stem}/flight.mp4">video</a> · ' if video else ""
        figs.append(
            f"{head}{img}<p>{links}<a href='{stem}/trajectory.csv'>trajectory.csv</a> · "
            f"<a href='{stem}/summary.json'>summary.json</a> · speeds {f.speed.min():.1f}-{f.speed.max():.1f} m/s</p>"
            + (f"<ul>{reps}</ul>" if reps else "")
        )
    verdict = {
        True: "<td class=ok>holds</td>",
        False: "<td class=bad>does not hold</td>",
        None: "<td>not judged</td>",
    }
    claim_rows = "".join(
        f"<tr><td>{e(c.paper)}</td><td>{e(c.measured)}</td>{verdict[c.holds]}</tr>" for c in claims
    )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>birdflight: the paper reproduced</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; color: #222; }}
img {{ max-width: 100%; border: 1px solid #ccc; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 0.3em 0.6em; vertical-align: top; }}
th {{ background: #eee; }} .ok {{ color: #176b1a; font-weight: bold; }} .bad {{ color: #a11; font-weight: bold; }}
</style></head><body>
<h1>The paper reproduced</h1>
<p>Generated by <code>birdflight reproduce</code> in {elapsed:.0f} s on this machine. Each of the paper's
results sits beside the project's. The paper's numbers are from its Table 2 (SGI Indigo2, MIPS R4400 250 MHz).</p>
<h2>Figs 8-10: the three sequences</h2>
{"".join(figs)}
<h2>Fig. 11: trajectories through the targets</h2>
<img src="fig11.png" alt="Fig. 11">
<h2>Table 2: CPU time S against duration D</h2>
<p>S is the simulation's own CPU time (best of several runs), as in the paper; start-up and JIT compilation are not in it.</p>
<table><tr><th>model</th><th>paper S (s)</th><th>paper D (s)</th><th>paper S/D</th><th>here S (s)</th><th>here D (s)</th><th>here S/D</th><th>speed-up</th></tr>
{"".join(rows)}</table>
<h2>The paper's qualitative claims</h2>
<table><tr><th>the paper</th><th>measured here</th><th>verdict</th></tr>{claim_rows}</table>
</body></html>
"""
