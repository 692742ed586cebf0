"""How often a targeted scenario passes its targets when its start is moved, for each search.

    .venv/bin/python benchmarks/steering_robustness.py scenarios/eagle_sweep.toml \
        [--dy -2 -1 0 1 2] [--dv -1 -0.5 0 0.5 1] [--search line closest] [--set KEY=VALUE ...]

Every combination of start height offset (m), start speed offset (m/s) and search is flown
with the real targeting loop (``core.targeting``).  A run passes when it does not blow up,
reaches every target but the last (for the paper's four: P1-P3; the paper itself expects P4
may be missed) and keeps its speed within 5-25 m/s, the goal of the targeting scenarios.
``--set`` overrides file-form keys first, e.g. ``--set control.cycle_time=0.5``.  Prints one
line per run and the pass count per search, and writes out/benchmarks/steering_robustness.json.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "out/benchmarks/steering_robustness.json"
SPEED_RANGE = (5.0, 25.0)  # m/s, the band


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *path, last = dotted.split(".")
    for key in path:
        data = data.setdefault(key, {})
    data[last] = value


def _run(job: tuple[dict[str, Any], float, float, str]) -> dict[str, Any]:
    from birdflight.core.flight import FlightError, fly
    from birdflight.scenario import from_dict

    data, dy, dv, search = job
    data = json.loads(json.dumps(data))
    x0, y0 = data["initial"]["position"]
    data["initial"]["position"] = [x0, y0 + dy]
    data["initial"]["speed"] = data["initial"]["speed"] + dv
    data["control"]["search"] = search
    row: dict[str, Any] = {"dy": dy, "dv": dv, "search": search}
    try:
        f = fly(from_dict(data))
    except FlightError as e:
        return row | {"blew_up": str(e), "passed": False}
    closest = [round(r.closest_distance, 2) for r in f.targets]
    speed = (round(float(f.speed.min()), 2), round(float(f.speed.max()), 2))
    reached = all(r.reached for r in f.targets[:-1]) if len(f.targets) > 1 else True
    ok = reached and SPEED_RANGE[0] <= speed[0] and speed[1] <= SPEED_RANGE[1]
    every = all(r.reached for r in f.targets)
    return row | {"closest_m": closest, "speed_mps": speed, "passed": ok, "all_reached": every}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--dy", type=float, nargs="+", default=[-2.0, -1.0, 0.0, 1.0, 2.0])
    ap.add_argument("--dv", type=float, nargs="+", default=[-1.0, -0.5, 0.0, 0.5, 1.0])
    ap.add_argument("--search", nargs="+", default=["line", "closest"])
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    data = tomllib.loads(args.scenario.read_text())
    for item in args.set:
        key, _, value = item.partition("=")
        _set(data, key, tomllib.loads(f"v = {value}")["v"])
    jobs = [(data, dy, dv, s) for s, dy, dv in itertools.product(args.search, args.dy, args.dv)]
    with multiprocessing.Pool(2) as pool:
        rows = pool.map(_run, jobs, chunksize=2)
    for r in rows:
        what = r.get("blew_up") or f"closest {r['closest_m']} m, speed {r['speed_mps']} m/s"
        print(
            f"{'PASS' if r['passed'] else 'fail'} {r['search']:8s} dy {r['dy']:+5.1f} dv {r['dv']:+5.1f}  {what}"
        )
    summary = {
        s: {
            "runs": sum(r["search"] == s for r in rows),
            "passed": sum(r["search"] == s and r["passed"] for r in rows),
            "blew_up": sum(r["search"] == s and "blew_up" in r for r in rows),
            "all_reached": sum(r["search"] == s and r.get("all_reached", False) for r in rows),
        }
        for s in args.search
    }
    for s, v in summary.items():
        print(
            f"{s}: {v['passed']} of {v['runs']} passed, {v['blew_up']} blew up, "
            f"{v['all_reached']} reached every target"
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(
        json.dumps(
            {"scenario": str(args.scenario), "set": args.set, "summary": summary, "runs": rows},
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
