"""What the unsteady aerodynamics (docs/model.md, O7) costs: S/D of the shipped sequences
flown with the quasi-steady and the unsteady model side by side, in one run.

The unsteady eagle does not stay aloft on the paper's beat (O7), so the ground is moved far
below and each flight runs its whole duration (or to a blow-up, reported); S is the simulation
loop's CPU time (the best of ``--repeats``), D the simulated time.  A flight that blows up has
paid for the wing tables of its whole duration (the hand-crafted kernel computes them before
it steps) but flown only part of it, so its S/D overstates the kernel's cost: the last column
flies both models again over the span the unsteady flight flew (less a step) and compares the
two over the same steps.

    .venv/bin/python benchmarks/unsteady_cost.py [--repeats 3] [--feathering 0.33:1]
    .venv/bin/python benchmarks/unsteady_cost.py --profile [--span 4.2]

``--feathering ROOT:TIP`` flies both models with the beat's dynamic twist (O7, item 7).
``--profile`` times the hand-crafted kernel over ``--span`` seconds with each of the unsteady
model's switches off in turn: the cost per step and per station and step beyond the
quasi-steady model's.
"""

from __future__ import annotations

import argparse

from birdflight.bench import SCENARIOS, scenario_dir
from birdflight.core import packing
from birdflight.core.flight import FlightError, fly
from birdflight.scenario import Scenario, load


def sd(scn: Scenario, repeats: int) -> tuple[float, float, str]:
    best, dur, end = float("inf"), 0.0, ""
    for _ in range(repeats):
        try:
            f = fly(scn)
        except FlightError as err:
            f = err.flight
        best, dur, end = min(best, f.cpu_seconds), f.duration, f.end
    return best, dur, end


def variant(base: Scenario, model: str, duration: float | None = None, **aero) -> Scenario:
    """``base`` flown with the aerodynamic ``model`` (and ``aero`` switches), the ground out of
    the way, over ``duration`` seconds if given."""
    sim = {"ground": -1e5, "min_altitude": None}
    if duration is not None:
        sim["duration"] = duration
    return base.model_copy(
        update={
            "simulation": base.simulation.model_copy(update=sim),
            "aero": base.aero.model_copy(update={"model": model, **aero}),
        }
    )


def table(repeats: int, root: float, tip: float) -> None:
    print(
        "| sequence | quasi-steady S/D | unsteady S/D | ratio | unsteady flight | ratio, same span |"
    )
    print("|---|---|---|---|---|---|")
    for name, file in SCENARIOS.items():
        base = load(scenario_dir() / file)
        feather = {"feathering_root": root, "feathering_tip": tip}
        base = base.model_copy(update={"beat": base.beat.model_copy(update=feather)})
        out = []
        for model in ("quasi_steady", "unsteady"):
            scn = variant(base, model)
            sd(scn, 1)  # compile or load the cache first
            out.append(sd(scn, repeats))
        (s0, d0, _), (s1, d1, end) = out
        same = (s1 / d1) / (s0 / d0)
        dt = base.simulation.dt
        if d1 < d0 - dt:  # it ended early: both models again over the span it flew
            span = dt * (int(d1 / dt) - 1)
            s2, d2, _ = sd(variant(base, "quasi_steady", span), repeats)
            s3, d3, _ = sd(variant(base, "unsteady", span), repeats)
            same = (s3 / d3) / (s2 / d2)
        print(
            f"| {name} | {s0 / d0:.2e} | {s1 / d1:.2e} | {(s1 / d1) / (s0 / d0):.2f} "
            f"| {d1:.1f} s, {end} | {same:.2f} |"
        )


def profile(repeats: int, span: float) -> None:
    base = load(scenario_dir() / SCENARIOS["handcrafted"])
    dt = base.simulation.dt
    steps = int(round(span / dt))
    n_st = packing.pack(base).stations.shape[0]
    cases: list[tuple[str, str, dict[str, bool]]] = [
        ("quasi-steady", "quasi_steady", {}),
        ("unsteady", "unsteady", {}),
        ("circulation_lag = false", "unsteady", {"circulation_lag": False}),
        ("added_mass = false", "unsteady", {"added_mass": False}),
        ("induced_drag = false", "unsteady", {"induced_drag": False}),
        ("stall = false", "unsteady", {"stall": False}),
        ("added_mass, stall = false", "unsteady", {"added_mass": False, "stall": False}),
    ]
    print(f"hand-crafted kernel, {span:.2f} s = {steps} steps of {dt} s, {n_st} stations")
    print(
        "| case | S (ms) | us per step | beyond quasi-steady: us per step | ns per station-step |"
    )
    print("|---|---|---|---|---|")
    s_qs = 0.0
    for label, model, aero in cases:
        scn = variant(base, model, span, **aero)
        sd(scn, 1)
        s, d, end = sd(scn, repeats)
        if abs(d - span) > dt:
            raise SystemExit(
                f"{label}: the flight ended at {d:.2f} s ({end}); choose a shorter span"
            )
        s_qs = s if model == "quasi_steady" else s_qs
        extra = (s - s_qs) / steps
        print(
            f"| {label} | {s * 1e3:.3f} | {s / steps * 1e6:.2f} | {extra * 1e6:.2f} "
            f"| {extra / n_st * 1e9:.0f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--feathering", default="0:0", help="shares at the shoulder and tip")
    ap.add_argument("--profile", action="store_true", help="the hand-crafted kernel per switch")
    ap.add_argument("--span", type=float, default=4.2, help="seconds flown by --profile")
    args = ap.parse_args()
    if args.profile:
        profile(max(args.repeats, 9), args.span)
        return
    root, tip = (float(x) for x in args.feathering.split(":"))
    table(args.repeats, root, tip)


if __name__ == "__main__":
    main()
