"""What the unsteady aerodynamics (docs/model.md, O7) costs: S/D of the shipped sequences
flown with the quasi-steady and the unsteady model side by side, in one run.

The unsteady eagle does not stay aloft on the paper's beat (O7), so the ground is moved far
below and each flight runs its whole duration (or to a blow-up, reported); S is the simulation
loop's CPU time (the best of ``--repeats``), D the simulated time.

    .venv/bin/python benchmarks/unsteady_cost.py [--repeats 3] [--feathering 0.33:1]

``--feathering ROOT:TIP`` flies both models with the beat's dynamic twist (O7, item 7).
"""

from __future__ import annotations

import argparse

from birdflight.bench import SCENARIOS, scenario_dir
from birdflight.core.flight import FlightError, fly
from birdflight.scenario import load


def sd(scn, repeats: int) -> tuple[float, float, str]:
    best, dur, end = float("inf"), 0.0, ""
    for _ in range(repeats):
        try:
            f = fly(scn)
        except FlightError as err:
            f = err.flight
        best, dur, end = min(best, f.cpu_seconds), f.duration, f.end
    return best, dur, end


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--feathering", default="0:0", help="shares at the shoulder and tip")
    args = ap.parse_args()
    root, tip = (float(x) for x in args.feathering.split(":"))
    print("| sequence | quasi-steady S/D | unsteady S/D | ratio | unsteady flight |")
    print("|---|---|---|---|---|")
    for name, file in SCENARIOS.items():
        base = load(scenario_dir() / file)
        feather = {"feathering_root": root, "feathering_tip": tip}
        base = base.model_copy(update={"beat": base.beat.model_copy(update=feather)})
        sim = base.simulation.model_copy(update={"ground": -1e5, "min_altitude": None})
        out = []
        for model in ("quasi_steady", "unsteady"):
            scn = base.model_copy(
                update={"simulation": sim, "aero": base.aero.model_copy(update={"model": model})}
            )
            sd(scn, 1)  # compile or load the cache first
            out.append(sd(scn, args.repeats))
        (s0, d0, _), (s1, d1, end) = out
        print(
            f"| {name} | {s0 / d0:.2e} | {s1 / d1:.2e} | {(s1 / d1) / (s0 / d0):.2f} "
            f"| {d1:.1f} s, {end} |"
        )


if __name__ == "__main__":
    main()
