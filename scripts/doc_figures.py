"""Regenerate the measured figures in docs/model.md from the code (``make figures``).

Every number of the docs that a flight or the wind tunnel gives is written between markers

    <!-- figures:NAME begin -->...<!-- figures:NAME end -->

by the function ``NAME`` below, so no figure is a hand copy.  ``--check`` writes nothing and
exits 1 when docs/model.md differs from what the code flies today (tests/test_report.py runs it).
``--images`` also redraws the README's pictures in docs/images/: Fig. 11 (matplotlib; a test
compares it with a fresh drawing) and the hand-crafted filmstrip (needs the render extra).

    .venv/bin/python scripts/doc_figures.py            # rewrite docs/model.md
    .venv/bin/python scripts/doc_figures.py --check    # exit 1 if it is stale
    .venv/bin/python scripts/doc_figures.py --images   # and redraw docs/images/*.png
"""

from __future__ import annotations

import argparse
import difflib
import math
import re
import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path

import numpy as np

from birdflight.core.flight import Flight, FlightError, fly
from birdflight.core.params import Aero, Scenario
from birdflight.core.tunnel import tunnel
from birdflight.scenario import load

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "model.md"
IMAGES = ROOT / "docs" / "images"
SCENARIOS = ROOT / "scenarios"
MARKER = re.compile(
    r"(<!-- figures:(?P<name>[a-z0-9_]+) begin -->)(?P<body>.*?)(<!-- figures:(?P=name) end -->)",
    re.S,
)


@cache
def scenario(name: str) -> Scenario:
    return load(SCENARIOS / f"eagle_{name}.toml")


def with_aero(scn: Scenario, aero: Aero) -> Scenario:
    return scn.model_copy(update={"aero": aero})


def flown(scn: Scenario) -> tuple[Flight | None, str | None]:
    """The flight, or (the flight up to its failure, how it failed)."""
    try:
        f = fly(scn)
    except FlightError as err:
        failure = getattr(err, "failure", None)
        what = (
            f"blows up at {failure.time:.1f} s ({failure.what.removeprefix('the ')})"
            if failure is not None
            else str(err)
        )
        return getattr(err, "flight", None), what
    failure = getattr(f, "failure", None)
    if failure is not None:  # a blow-up after the course, the flight kept
        return f, f"blows up at {failure.time:.1f} s, after the course"
    return f, None


@cache
def flight(name: str, aero: str = "default") -> tuple[Flight | None, str | None]:
    return flown(with_aero(scenario(name), AERO[aero]))


def _variant(**switches: bool) -> Aero:
    return Aero.model_validate({**Aero.paper().model_dump(), **switches})


#: The O5 rows: the paper's aerodynamics, then each addition on top of the one before.
AERO = {
    "paper": Aero.paper(),
    "stall": _variant(stall=True),
    "induced": _variant(stall=True, induced_drag=True),
    "default": Aero(),
}
AERO_LABEL = {
    "paper": "the paper's (`Aero.paper()`)",
    "stall": "+ stall cap 1.8",
    "induced": "+ induced drag",
    "default": "+ body drag (the default)",
}


def _speeds(f: Flight) -> str:
    return f"{f.speed.min():.1f}-{f.speed.max():.1f}"


def _closest(f: Flight) -> str:
    return " / ".join(f"{r.closest_distance:.2f}" for r in f.targets)


def o5() -> str:
    """The O5 table: tunnel forces and the shipped flights under each aerodynamics."""
    rows = [
        "| aerodynamics | thrust at 10 m/s (N) | normal force at 10 m/s (N) | thrust at 20 m/s (N) "
        "| hand-crafted speed range (m/s) | moment-model P1-P4 closest (m) "
        "| moment-model speed range (m/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    body = math.radians(5.0)
    for key, aero in AERO.items():
        scn = with_aero(scenario("handcrafted"), aero)
        at10 = tunnel(scn, 10.0, body).means()
        at20 = tunnel(scn, 20.0, body).means()
        hand, hand_err = flight("handcrafted", key)
        mom, mom_err = flight("moment", key)
        hand_cell = hand_err if hand_err else _speeds(hand)  # type: ignore[arg-type]
        if mom_err or mom is None:
            mom_cells = [mom_err or "no flight", "-"]
        else:
            mom_cells = [_closest(mom), _speeds(mom)]
        rows.append(
            f"| {AERO_LABEL[key]} | {at10['thrust_N']:.1f} | {at10['normal_N']:.1f} "
            f"| {at20['thrust_N']:.1f} | {hand_cell} | {' | '.join(mom_cells)} |"
        )
    return "\n" + "\n".join(rows) + "\n"


#: The O7 rows: the default quasi-steady model, the unsteady model, and the unsteady model with
#: one of its effects switched off at a time; then the two models with no addition at all.
UNSTEADY = {
    "the default (quasi-steady)": Aero(),
    "unsteady": Aero(model="unsteady"),
    "unsteady, no circulation lag": Aero(model="unsteady", circulation_lag=False),
    "unsteady, no added mass": Aero(model="unsteady", added_mass=False),
    "unsteady, suction efficiency 0.8": Aero(model="unsteady", suction_efficiency=0.8),
    "unsteady, attached flow past stall (`stall = false`)": Aero(model="unsteady", stall=False),
    "unsteady, no stall, no circulation lag": Aero(
        model="unsteady", stall=False, circulation_lag=False
    ),
    "unsteady, no stall, no added mass": Aero(model="unsteady", stall=False, added_mass=False),
    "the paper's (`Aero.paper()`)": Aero.paper(),
    "unsteady, no stall, induced or body drag": Aero.paper().model_copy(
        update={"model": "unsteady"}
    ),
}
#: The O7 rows with the beat's dynamic twist (feathering): the shares derived in docs/model.md
#: (O7, "Feathering") for the eagle, kappa 0.33 at the shoulder to 1.0 at the tip.
FEATHERING = {"feathering_root": 0.33, "feathering_tip": 1.0}
FEATHERED = {
    "quasi-steady, feathering 0.33-1.0": Aero(),
    "unsteady, feathering 0.33-1.0": Aero(model="unsteady"),
}


def o7() -> str:
    """The O7 table: tunnel forces and the hand-crafted flight under each unsteady variant."""
    rows = [
        "| aerodynamics | thrust at 10 m/s (N) | normal force at 10 m/s (N) "
        "| thrust at 20 m/s (N) | normal force at 20 m/s (N) | hand-crafted flight |",
        "|---|---|---|---|---|---|",
    ]
    body = math.radians(5.0)
    rows_in = [(label, aero, {}) for label, aero in UNSTEADY.items()]
    rows_in += [(label, aero, FEATHERING) for label, aero in FEATHERED.items()]
    for label, aero, beat in rows_in:
        scn = with_aero(scenario("handcrafted"), aero)
        scn = scn.model_copy(update={"beat": scn.beat.model_copy(update=beat)})
        at10 = tunnel(scn, 10.0, body).means()
        at20 = tunnel(scn, 20.0, body).means()
        f, err = flown(scn)
        if err or f is None:
            cell = err or "no flight"
        else:
            cell = f"{_speeds(f)} m/s"
            if f.end != "duration":
                cell += f", ends at {f.t[-1]:.1f} s ({f.end})"
        rows.append(
            f"| {label} | {at10['thrust_N']:.1f} | {at10['normal_N']:.1f} "
            f"| {at20['thrust_N']:.1f} | {at20['normal_N']:.1f} | {cell} |"
        )
    return "\n" + "\n".join(rows) + "\n"


def convergence() -> str:
    """The hand-crafted flight at dt = 0.02, 0.01 and 0.005 s: largest position changes."""
    base = scenario("handcrafted")
    runs = []
    for dt in (0.02, 0.01, 0.005):
        sim = base.simulation.model_copy(update={"dt": dt})
        runs.append(fly(base.model_copy(update={"simulation": sim})))

    def gap(a: Flight, b: Flight) -> float:
        k = round(a.scenario.simulation.dt / b.scenario.simulation.dt)
        return float(max(np.abs(a.x - b.x[::k]).max(), np.abs(a.y - b.y[::k]).max()))

    d1, d2 = gap(runs[0], runs[1]), gap(runs[1], runs[2])
    return (
        f"the largest position change from dt = 0.02 s to 0.01 s is {d1:.3f} m, from 0.01 to\n"
        f"0.005 s {d2:.3f} m (ratio {d1 / d2:.1f}"
    )


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _targets_sentence(f: Flight) -> str:
    """'reaches P1, P2 and P3 (closest approaches ...) and misses P4 by 3.3 m'."""
    hit = [r for r in f.targets if r.reached]
    miss = [r for r in f.targets if not r.reached]
    parts = []
    if hit:
        which = (
            "all four targets"
            if not miss and len(hit) == 4
            else _and([f"P{r.index + 1}" for r in hit])
        )
        dist = ", ".join(f"{r.closest_distance:.2f}" for r in hit)
        parts.append(f"reaches {which} (closest approaches {dist} m)")
    if miss:
        parts.append(
            "misses " + _and([f"P{r.index + 1} by {r.closest_distance:.1f} m" for r in miss])
        )
    return " and ".join(parts)


def scenarios() -> str:
    """One row per shipped scenario, as flown today."""
    rows = [
        "| scenario | duration (s) | speed (m/s) | body angle (deg) | P1-P4 closest (m) | reached |",
        "|---|---|---|---|---|---|",
    ]
    for name in ("handcrafted", "moment", "sweep"):
        f, err = flight(name)
        if f is None:
            rows.append(f"| `eagle_{name}.toml` | {err} | | | | |")
            continue
        th = np.degrees(f.body_angle)
        closest = _closest(f) if f.targets else "-"
        reached = " ".join("yes" if r.reached else "no" for r in f.targets) if f.targets else "-"
        rows.append(
            f"| `eagle_{name}.toml` | {f.duration:.1f}{' (' + err + ')' if err else ''} "
            f"| {_speeds(f)} | {th.min():.0f} to {th.max():+.0f} | {closest} | {reached} |"
        )
    return "\n" + "\n".join(rows) + "\n"


def moment_summary() -> str:
    f, err = flight("moment")
    if f is None or err:
        return f"It {err}."
    th = np.degrees(f.body_angle)
    return (
        f"It {_targets_sentence(f)}, at\n"
        f"{_speeds(f)} m/s, with the body angle between {th.min():.0f} and {th.max():+.0f} deg."
    )


def sweep_summary() -> str:
    f, err = flight("sweep")
    if f is None or err:
        return f"The shipped `eagle_sweep.toml` {err}."
    from birdflight.core import kernel as K

    steering = f.target >= 0
    zc = np.degrees(f.rec[:, 1 + K.S_ZC])
    th = np.degrees(f.body_angle)
    after = zc[~steering] if (~steering).any() else zc[-1:]
    p4 = f.targets[3] if len(f.targets) > 3 else None
    why = (
        " (P4 lies 16 m after P3: the bird would need a sharper pull-out of its descent, the\n"
        "paper's own example of a target too close to the one before)"
        if p4 is not None and not p4.reached
        else ""
    )
    return (
        f"With these the shipped `eagle_sweep.toml` flies its {f.duration:.1f} s at {_speeds(f)} m/s\n"
        f"and {_targets_sentence(f)}{why}.  The controlled\n"
        f"sweep ranges over {zc[steering].min():.0f} to {zc[steering].max():.0f} deg while the bird\n"
        f"steers, and up to {after.max():.0f} deg in the glide after the targets.  The body pitches\n"
        f"through {th.min():.0f} to {th.max():+.0f} deg"
    )


def closing_in() -> str:
    """Range of the closest approaches to the targets reached in the targeting scenarios."""
    d = [
        r.closest_distance
        for name in ("moment", "sweep")
        if (f := flight(name)[0]) is not None
        for r in f.targets
        if r.reached
    ]
    return f"{min(d):.1f}-{max(d):.1f} m" if d else "no target reached"


FIGURES: dict[str, Callable[[], str]] = {
    "closing_in": closing_in,
    "o5": o5,
    "o7": o7,
    "convergence": convergence,
    "scenarios": scenarios,
    "moment_summary": moment_summary,
    "sweep_summary": sweep_summary,
}


def render(text: str) -> str:
    """``text`` with every marked figure recomputed; an unknown marker name is an error."""

    def fill(m: re.Match[str]) -> str:
        name = m["name"]
        if name not in FIGURES:
            raise KeyError(f"docs marker figures:{name} has no function in {__file__}")
        return m.group(1) + FIGURES[name]() + m.group(4)

    return MARKER.sub(fill, text)


def fig11(path: Path) -> None:
    """The README's Fig. 11: the moment and sweep flights through P1-P4 (as in the report)."""
    from birdflight.export.report import _fig11

    _fig11({m: flight(m)[0] for m in ("moment", "sweep")}, path)


def filmstrip(path: Path) -> None:
    """The README's filmstrip of the hand-crafted flight (needs the render extra)."""
    import shutil
    import tempfile

    from birdflight.export import video

    f, err = flight("handcrafted")
    if f is None:
        raise RuntimeError(f"the hand-crafted flight failed: {err}")
    with tempfile.TemporaryDirectory() as tmp:
        video.render(f, Path(tmp))
        shutil.copyfile(Path(tmp) / "filmstrip.png", path)


def images() -> None:
    fig11(IMAGES / "fig11.png")
    print(f"drew {IMAGES / 'fig11.png'}")
    try:
        filmstrip(IMAGES / "filmstrip_handcrafted.png")
    except ImportError as err:
        print(f"filmstrip not redrawn (needs the render extra): {err}", file=sys.stderr)
        return
    print(f"drew {IMAGES / 'filmstrip_handcrafted.png'}")


def marker_names(text: str) -> list[str]:
    return [m["name"] for m in MARKER.finditer(text)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if docs/model.md is stale")
    ap.add_argument("--images", action="store_true", help="also redraw docs/images/*.png")
    args = ap.parse_args(argv)
    if args.images and not args.check:
        images()
    old = DOC.read_text()
    new = render(old)
    missing = set(FIGURES) - set(marker_names(old))
    if missing:
        print(f"docs/model.md lacks the markers of: {', '.join(sorted(missing))}", file=sys.stderr)
        return 1
    if args.check:
        if new != old:
            sys.stdout.writelines(
                difflib.unified_diff(
                    old.splitlines(True), new.splitlines(True), "docs/model.md", "regenerated"
                )
            )
            print("docs/model.md is stale: run `make figures`", file=sys.stderr)
            return 1
        return 0
    if new != old:
        DOC.write_text(new)
        print("rewrote docs/model.md")
    else:
        print("docs/model.md is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
