"""Random courses in the plane, as a user would draw them, flown by each steering model.

    .venv/bin/python benchmarks/user_courses.py [--courses 200] [--angles 25 10] \
        [--models moment sweep] [--search energy] [--seed 0] [--jobs 2] [--set KEY=VALUE ...]
        [--unset KEY ...] [--only I ...] [--out FILE]

A course is 3 or 4 targets drawn from a seed: the first 40-70 m ahead of the scenario's start,
each next one 20-45 m further on, every leg climbing or descending at an angle drawn uniformly
from +-ANGLE deg.  Each course is laid from the shipped scenario of the model
(scenarios/eagle_<model>.toml), everything else unchanged but ``control.search`` and the
``--set`` overrides and
``--unset`` removals.  A flight works when it does not blow up, passes every target within 2 m,
keeps its speed within 5-25 m/s and its body within 60 deg of its path up to the landing (the
land phase's start; the landing guidance then flies the bird down, and how each flight ended,
landed or crashed, is counted apart).  Prints the rates per model and angle range, and writes
out/benchmarks/user_courses.json (or ``--out``).  ``--only`` flies just the courses of those
numbers (the same draw as the full run: course I of seed 0 is always the same), to iterate on
one class of failures; the rates printed are then those of that subset.

``--dims 3`` flies courses in 3-D instead (``course_3d``): the scenario in 6-DOF under course
control (``control.lateral = "course"``), its first phase only (no glide, landing phase or
landing: the landing guidance flies in the vertical plane), from its cruise speed, each leg
60-100 m long, turning by up to +-``--turn`` deg (120) from the leg before (the first leg
within half that of the heading) and climbing at up to +-ANGLE deg, for as long as the track
course control plans (its circles too: ``planned_duration``) takes at 0.8 times the cruise
speed, and 3 s.  A corner is "within the
turn radius" when the track can round it at the bird's cruise speed and 30 deg of bank
(radius R = V^2 / (g tan 30 deg)) in half of each leg beside it: R tan(turn / 2) at most half
the shorter leg.  Rates are printed for all courses and for those whose every corner is.
Each 3-D course is judged before its flight by ``envelope.course_3d`` (the vertical plan
along the unrolled ground track, and the tightest level turn at any speed of the band):
courses with a target out of reach are set apart, as in the plane (all flown courses are
counted too).  ``--classify`` then prints each failing 3-D course with its largest roll and
sideslip and its class (``lateral_class``: a blow-up by sideslip build-up or roll-over, the
first missed target passed above, below, outside or inside its turn, speed or body angle).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import random
import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "out/benchmarks/user_courses.json"
SPEED_BAND = (5.0, 25.0)  # m/s, the eagle's band (issue 9)
BODY_OFF_PATH = 60.0  # deg
RADIUS = 2.0  # m


def course(rng: random.Random, start: tuple[float, float], heading: int, angle: float) -> list:
    """3 or 4 targets from ``start`` (see the module text)."""
    x, y = start
    out = []
    for k in range(rng.choice([3, 4])):
        d = rng.uniform(40.0, 70.0) if k == 0 else rng.uniform(20.0, 45.0)
        a = math.radians(rng.uniform(-angle, angle))
        x, y = x + heading * d, y + d * math.tan(a)
        out.append([round(x, 2), round(y, 2)])
    return out


def course_3d(
    rng: random.Random, start: tuple[float, float], heading: int, angle: float, turn: float
) -> list:
    """3 or 4 targets [X, Y, Z] from ``start`` (see the module text)."""
    x, y, z = start[0], start[1], 0.0
    track = 0.0 if heading > 0 else math.pi  # from +X toward +Z
    out = []
    for k in range(rng.choice([3, 4])):
        d = rng.uniform(60.0, 100.0)
        track += math.radians(rng.uniform(-turn, turn) * (0.5 if k == 0 else 1.0))
        a = math.radians(rng.uniform(-angle, angle))
        x, z, y = x + d * math.cos(track), z + d * math.sin(track), y + d * math.tan(a)
        out.append([round(x, 2), round(y, 2), round(z, 2)])
    return out


def planned_duration(scn: Any, cruise: float) -> float:
    """A 3-D course's flight time (s): the length of the track course control plans
    (``spiral.plan``: the ground track with the circles of any spiral, each leg's height
    change along it) at 0.8 times the cruise speed, the slowest the speed plan flies it at
    but for the braking of a descent, and 3 s on.  The straight line between the targets
    is far shorter than a track with circles in it."""
    from birdflight.core.envelope import steady_angle
    from birdflight.core.spiral import plan
    from birdflight.core.sweep_attitude import energy_control

    track = plan(scn, energy_control(scn), steady_angle).track
    heights = [float(scn.initial.position[1]), *[float(p[1]) for p in scn.target_points]]
    marks = [0.0, *track.marks]
    length = sum(
        math.hypot(marks[k + 1] - marks[k], heights[k + 1] - heights[k])
        for k in range(len(marks) - 1)
    )
    return round(length / (0.8 * cruise) + 3.0, 1)


def corners_within(targets: list, start: tuple[float, float], radius: float) -> bool:
    """Every corner of the course (the start's heading counted as the first leg's) can be
    rounded on ``radius`` within half of the legs beside it."""
    pts = [(start[0], 0.0)] + [(t[0], t[2]) for t in targets]
    for a, b, c in zip(pts, pts[1:], pts[2:], strict=False):
        l1 = math.hypot(b[0] - a[0], b[1] - a[1])
        l2 = math.hypot(c[0] - b[0], c[1] - b[1])
        t1 = math.atan2(b[1] - a[1], b[0] - a[0])
        t2 = math.atan2(c[1] - b[1], c[0] - b[0])
        bend = abs(math.atan2(math.sin(t2 - t1), math.cos(t2 - t1)))
        if radius * math.tan(0.5 * bend) > 0.5 * min(l1, l2):
            return False
    return True


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *path, last = dotted.split(".")
    for key in path:
        data = data.setdefault(key, {})
    data[last] = value


def fly_course(job: tuple) -> dict[str, Any]:
    """Fly one course; the figures that decide whether it works."""
    import numpy as np

    from birdflight.core.flight import FlightError, fly
    from birdflight.scenario import from_dict

    model, angle, seed, search, sets, unsets = job[:6]
    dims, turn = job[6:8] if len(job) > 6 else (2, 0.0)
    skip_outside = bool(job[8]) if len(job) > 8 else False
    data = tomllib.loads((ROOT / f"scenarios/eagle_{model}.toml").read_text())
    data["control"]["search"] = search
    for kv in sets:
        key, value = kv.split("=", 1)
        _set(data, key, tomllib.loads(f"v = {value}")["v"])
    for dotted in unsets:
        *path, last = dotted.split(".")
        node = data
        for key in path:
            node = node.get(key, {})
        node.pop(last, None)
    ini = data["initial"]
    rng = random.Random(f"{model}-{angle}-{seed}")
    within = True
    if dims == 3:
        from birdflight.core.energy import EnergyControl

        data["targets"] = course_3d(rng, tuple(ini["position"]), ini.get("heading", 1), angle, turn)
        data["simulation"] = {**data.get("simulation", {}), "dynamics": "6dof"}
        data["control"]["lateral"] = "course"
        data["phases"] = data["phases"][:1]
        data.pop("landing", None)
        if min(t[1] for t in data["targets"]) >= data["simulation"].get("ground", 0.0):
            cruise = EnergyControl(from_dict({**data, "targets": []})).cruise
            ini["speed"] = round(cruise, 3)
            data["simulation"]["duration"] = planned_duration(from_dict(data), cruise)
            g = 9.80665
            within = corners_within(
                data["targets"],
                tuple(ini["position"]),
                cruise**2 / (g * math.tan(math.radians(30))),
            )
    else:
        data["targets"] = course(rng, tuple(ini["position"]), ini.get("heading", 1), angle)
    if min(t[1] for t in data["targets"]) < data.get("simulation", {}).get("ground", 0.0):
        return {
            "model": model,
            "angle": angle,
            "seed": seed,
            "targets": data["targets"],
            "outside": "a target below the ground",
        }
    scn = from_dict(data)
    from birdflight.core.envelope import course as plan

    if dims == 3:  # judged in 3-D: along the ground track and its turns
        from birdflight.core.envelope import course_3d as plan_3d

        legs = plan_3d(scn)
    else:
        legs = plan(scn)
    verdicts = [leg.verdict for leg in legs]
    outside = [leg.cause for leg in legs if leg.verdict == "out of reach"]
    if skip_outside and outside:  # set apart before the flight, and not flown
        return {
            "model": model,
            "angle": angle,
            "seed": seed,
            "targets": data["targets"],
            "verdicts": verdicts,
            "envelope_causes": outside,
            "skipped": True,
        }
    blew = None
    try:
        f = fly(scn)
    except FlightError as err:
        f, blew = err.flight, str(err)
    # The course is judged up to the landing: from the land phase on, the landing guidance
    # flies the bird down to its touchdown (reported apart: end and touchdown).
    from birdflight.core.landing import land_start, touchdown_of

    t_land = land_start(scn)
    course_rows = f.t < t_land if t_land is not None else np.ones(len(f.t), dtype=bool)
    speed = f.speed[course_rows]
    off = np.degrees(np.abs(f.body_angle - f.climb_angle))[course_rows]
    touch = touchdown_of(scn, f.rec, f.end)
    misses = [t.closest_distance for t in f.targets]
    # (in the vertical plane: a 3-D course's details are those of its X and Y)
    detail = target_detail([t[:2] for t in data["targets"]], ini, f, t_land)
    lateral = lateral_detail(data["targets"], ini, f) if dims == 3 else None
    works = (
        blew is None
        and all(t.closest_distance <= RADIUS for t in f.targets)
        and SPEED_BAND[0] <= speed.min()
        and speed.max() <= SPEED_BAND[1]
        and off.max() <= BODY_OFF_PATH
    )
    return {
        "model": model,
        "angle": angle,
        "seed": seed,
        "targets": data["targets"],
        "works": bool(works),
        "reached": sum(t.reached for t in f.targets),
        "n_targets": len(f.targets),
        "misses_m": misses,
        "speed": [float(speed.min()), float(speed.max())],
        "body_off_path_max_deg": float(off.max()),
        "blew_up": blew,
        "end": f.end,
        "touchdown": None if touch is None else touch.to_dict()["what"],
        "cpu_per_second": f.cpu_seconds / max(f.duration, 1e-9),
        "causes": [t.cause for t in f.targets if t.cause],
        "verdicts": verdicts,
        "envelope_causes": outside,
        "detail": detail,
        "corners_within": within,
        "lateral": lateral,
    }


def lateral_detail(targets: list, ini: dict[str, Any], f: Any) -> dict[str, Any]:
    """A 3-D flight's lateral figures (``--classify``): the largest roll, sideslip and yaw
    rate (deg, deg/s) and when, the speed range, and per target the closest approach in 3-D
    split into its height (+ above) and its horizontal offset (+ outside the turn at it)."""
    import numpy as np

    from birdflight.core import kernel as K
    from birdflight.core.kernel_sixdof import rotation

    rec = f.rec
    q = [f.sixdof_slot(i) for i in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    roll = np.degrees([K.euler_angles(*row)[2] for row in zip(*q, strict=True)])
    wx, wy = (f.scenario.wind.velocity[0], f.scenario.wind.velocity[1])
    u = wx - f.vx, wy - f.vy, -f.vz
    beta = []
    for i in range(len(rec)):
        r = rotation(*(c[i] for c in q))
        ubx = r[0] * u[0][i] + r[3] * u[1][i] + r[6] * u[2][i]
        uby = r[1] * u[0][i] + r[4] * u[1][i] + r[7] * u[2][i]
        ubz = r[2] * u[0][i] + r[5] * u[1][i] + r[8] * u[2][i]
        beta.append(math.degrees(math.atan2(-ubz, math.hypot(ubx, uby))))
    beta_a = np.array(beta)
    yaw_rate = np.degrees(f.sixdof_slot(K.S3_R))
    t = rec[:, 0]
    pts = [(ini["position"][0], 0.0), *[(p[0], p[2]) for p in targets]]
    per = []
    for k, (tx, ty, tz) in enumerate(targets):
        d = np.sqrt((f.x - tx) ** 2 + (f.y - ty) ** 2 + (f.z - tz) ** 2)
        i = int(np.argmin(d))
        hx, hz = f.x[i] - tx, f.z[i] - tz
        outside = None
        if k + 2 <= len(pts) - 1:  # the turn at this target: outside = away from its centre
            (ax, az), (bx, bz), (cx, cz) = pts[k], pts[k + 1], pts[k + 2]
            turn = (bx - ax) * (cz - bz) - (bz - az) * (cx - bx)  # > 0: turns toward +Z
            # the turn's inside lies toward the bisector of the two legs' directions
            ix, iz = (
                (cx - bx) / math.hypot(cx - bx, cz - bz),
                (cz - bz) / math.hypot(cx - bx, cz - bz),
            )
            jx, jz = (
                (ax - bx) / math.hypot(ax - bx, az - bz),
                (az - bz) / math.hypot(ax - bx, az - bz),
            )
            mx, mz = ix + jx, iz + jz
            outside = float(-(hx * mx + hz * mz) / max(math.hypot(mx, mz), 1e-9)) if turn else 0.0
        per.append(
            {
                "miss_m": float(d[i]),
                "above_m": float(f.y[i] - ty),
                "aside_m": float(math.hypot(hx, hz)),
                "outside_m": outside,
                "t": float(t[i]),
            }
        )
    j = int(np.argmax(np.abs(beta_a)))
    k = int(np.argmax(np.abs(roll)))
    return {
        "roll_max_deg": float(roll[k]),
        "roll_max_t": float(t[k]),
        "sideslip_max_deg": float(beta_a[j]),
        "sideslip_max_t": float(t[j]),
        "yaw_rate_max_deg_s": float(np.max(np.abs(yaw_rate))),
        "targets": per,
    }


def target_detail(
    targets: list, ini: dict[str, Any], f: Any, t_land: float | None
) -> list[dict[str, Any]]:
    """Per target, what a miss is classified by (``--classify``): the closest approach's
    distance, the bird's height above the target there (m, + above), its speed and time
    there, whether the land phase had begun, the slope of the leg into the target and of the
    next one (deg, + climbing along the heading), the turn between them and the leg's length."""
    import numpy as np

    h = ini.get("heading", 1)
    pts = [tuple(ini["position"]), *map(tuple, targets)]
    out = []
    for k, (tx, ty) in enumerate(targets):
        d = np.hypot(f.x - tx, f.y - ty)
        i = int(np.argmin(d))
        (x0, y0), (x1, y1) = pts[k], pts[k + 1]
        slope = math.degrees(math.atan2(y1 - y0, h * (x1 - x0)))
        nxt = None
        if k + 2 < len(pts):
            x2, y2 = pts[k + 2]
            nxt = math.degrees(math.atan2(y2 - y1, h * (x2 - x1)))
        out.append(
            {
                "miss_m": float(d[i]),
                "above_m": float(f.y[i] - ty),
                "speed": float(f.speed[i]),
                "t": float(f.t[i]),
                "after_land_start": bool(t_land is not None and f.t[i] >= t_land),
                "slope_deg": slope,
                "next_slope_deg": nxt,
                "turn_deg": None if nxt is None else nxt - slope,
                "leg_m": math.hypot(x1 - x0, y1 - y0),
            }
        )
    return out


def miss_class(r: dict[str, Any]) -> tuple[int, str] | None:
    """The first target a failing course misses and its class: where on the course (the first
    leg, from the level start; a reversal, the leg climbing where the one before descends or
    the other way round; or a leg of the same sense as the one before) and whether the bird
    passed above or below; None when it misses none (a speed, body-angle or blow-up failure)."""
    for k, d in enumerate(r["detail"]):
        if d["miss_m"] > RADIUS:
            side = "above" if d["above_m"] > 0 else "below"
            sense = "climb" if d["slope_deg"] > 0 else "descent"
            if k == 0:
                where = "first leg"
            elif (d["slope_deg"] > 0) != (r["detail"][k - 1]["slope_deg"] > 0):
                where = "reversal"
            else:
                where = "same sense"
            return k, f"{where}, {sense}, passed {side}"
    return None


#: The sideslip (deg) beyond which a 3-D blow-up counts as a sideslip build-up: 20 deg, the
#: yaw damper's reference sideslip (5 deg) four times over, past its sweep authority.
SIDESLIP_BUILT = 20.0


def lateral_class(r: dict[str, Any]) -> str:
    """A failing 3-D course's class: a blow-up by sideslip build-up or by roll-over, the first
    missed target passed above, below, outside or inside its turn, or speed or body angle."""
    lat = r["lateral"]
    if r["blew_up"]:
        if abs(lat["sideslip_max_deg"]) > SIDESLIP_BUILT:
            return "blow-up: sideslip build-up"
        return "blow-up: roll-over" if abs(lat["roll_max_deg"]) > 60.0 else "blow-up: other"
    for d in lat["targets"]:
        if d["miss_m"] > RADIUS:
            if abs(d["above_m"]) >= d["aside_m"]:
                return f"miss, passed {'above' if d['above_m'] > 0 else 'below'}"
            if d["outside_m"] is None:
                return "miss, passed aside (last target)"
            return f"miss, passed {'outside' if d['outside_m'] > 0 else 'inside'} the turn"
    lo, hi = r["speed"]
    if not (SPEED_BAND[0] <= lo and hi <= SPEED_BAND[1]):
        return "speed out of the band"
    return "body off its path"


def classify_3d(failed: list[dict[str, Any]]) -> None:
    """Print the failing 3-D courses (``--classify``) and a count by ``lateral_class``."""
    print("     seed  verdicts  roll max (t)      sideslip max (t)  speed m/s    class")
    counts: dict[str, int] = {}
    for r in failed:
        what = lateral_class(r)
        counts[what] = counts.get(what, 0) + 1
        lat = r["lateral"]
        print(
            f"    {r['seed']:5d}  {''.join(v[0] for v in r['verdicts']):8s}  "
            f"{lat['roll_max_deg']:6.1f} ({lat['roll_max_t']:5.1f} s)  "
            f"{lat['sideslip_max_deg']:6.1f} ({lat['sideslip_max_t']:5.1f} s)  "
            f"{r['speed'][0]:4.1f}-{r['speed'][1]:4.1f}  {what}; misses "
            f"{[round(d, 1) for d in r['misses_m']]}"
        )
    for what, n in sorted(counts.items(), key=lambda kv: -kv[1]):
        print(f"    {n:3d}  {what}")


def classify(failed: list[dict[str, Any]]) -> None:
    """Print the failing courses (``--classify``) and a count by ``miss_class``."""
    print(
        "     seed  miss at  miss m  above m  speed m/s  slope  before  after  leg m  "
        "verdicts  class"
    )
    counts: dict[str, int] = {}
    for r in failed:
        got = miss_class(r)
        if got is None:
            what = "no miss: " + (
                "blew up"
                if r["blew_up"]
                else f"speed {r['speed']}, body {r['body_off_path_max_deg']:.0f} deg off its path"
            )
            counts[what] = counts.get(what, 0) + 1
            print(f"    {r['seed']:5d}  {what}")
            continue
        k, what = got
        counts[what] = counts.get(what, 0) + 1
        d = r["detail"][k]
        before = "start" if k == 0 else f"{r['detail'][k - 1]['slope_deg']:5.1f}"
        after = "-" if d["next_slope_deg"] is None else f"{d['next_slope_deg']:5.1f}"
        verdicts = "".join(v[0] for v in r["verdicts"])
        print(
            f"    {r['seed']:5d}  P{k + 1} of {r['n_targets']}  {d['miss_m']:6.1f}  "
            f"{d['above_m']:7.1f}  {d['speed']:9.1f}  {d['slope_deg']:5.1f}  {before:>6s}  "
            f"{after:>5s}  {d['leg_m']:5.1f}  {verdicts:8s}  {what}"
        )
    for what, n in sorted(counts.items(), key=lambda kv: -kv[1]):
        print(f"    {n:3d}  {what}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--courses", type=int, default=200)
    ap.add_argument(
        "--only", type=int, nargs="+", default=None, metavar="I", help="fly only these courses"
    )
    ap.add_argument("--out", type=Path, default=OUT, help="where the rows go (JSON)")
    ap.add_argument("--angles", type=float, nargs="+", default=[25.0, 10.0])
    ap.add_argument("--models", nargs="+", default=["moment", "sweep"])
    ap.add_argument("--search", default="energy")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument(
        "--unset",
        action="append",
        default=[],
        metavar="KEY",
        help="drop a key of the shipped scenario (its default applies), e.g. control.cg_shift_limit",
    )
    ap.add_argument("--dims", type=int, choices=[2, 3], default=2, help="courses in 3-D: 3")
    ap.add_argument("--turn", type=float, default=120.0, help="3-D: largest turn between legs, deg")
    ap.add_argument("--list", action="store_true", help="print every course")
    ap.add_argument(
        "--skip-outside",
        action="store_true",
        help="do not fly the courses the envelope sets apart (a target out of reach)",
    )
    ap.add_argument(
        "--classify",
        action="store_true",
        help="print each failing course within the envelope: its first missed target and the "
        "legs around it, and a count by class (docs/model.md, 'The course plan')",
    )
    args = ap.parse_args()
    jobs = [
        (
            m,
            a,
            args.seed * 100_000 + i,
            args.search,
            args.set,
            args.unset,
            args.dims,
            args.turn,
            args.skip_outside,
        )
        for m in args.models
        for a in args.angles
        for i in (args.only if args.only is not None else range(args.courses))
    ]
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        rows = pool.map(fly_course, jobs, chunksize=4)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1))
    print(
        f"{'model':8s} {'angle':>6s} {'works':>7s} {'all hit':>8s} {'speed ok':>9s} "
        f"{'blow-ups':>9s} {'median miss':>12s} {'speed range':>14s}"
    )
    for m in args.models:
        for a in args.angles:
            every = [r for r in rows if r["model"] == m and r["angle"] == a]
            flown = [r for r in every if "outside" not in r]
            rs = [r for r in flown if "out of reach" not in r["verdicts"]]
            n = len(rs)
            plan_ok = [r for r in rs if all(v == "reachable" for v in r["verdicts"])]
            print(
                f"{m:8s} {a:6.0f} of {len(every)} courses: {len(every) - len(flown)} with a "
                f"target below the ground and {len(flown) - n} with one out of the envelope "
                f"set apart; {n} within it ({len(plan_ok)} all 'reachable', "
                f"{n - len(plan_ok)} with a 'marginal' target); works on the all-'reachable': "
                f"{sum(r['works'] for r in plan_ok) / max(len(plan_ok), 1):.1%}"
            )
            works = sum(r["works"] for r in rs) / n
            hit = sum(all(d <= RADIUS for d in r["misses_m"]) for r in rs) / n
            sp = (
                sum(SPEED_BAND[0] <= r["speed"][0] and r["speed"][1] <= SPEED_BAND[1] for r in rs)
                / n
            )
            blow = sum(r["blew_up"] is not None for r in rs)
            ends: dict[str, int] = {}
            for r in rs:
                ends[r["end"]] = ends.get(r["end"], 0) + 1
            miss = sorted(d for r in rs for d in r["misses_m"])
            lo = min(r["speed"][0] for r in rs)
            hi = max(r["speed"][1] for r in rs)
            print(
                f"{m:8s} {a:6.0f} {works:7.1%} {hit:8.1%} {sp:9.1%} {blow:9d} "
                f"{miss[len(miss) // 2]:10.2f} m {lo:6.1f}-{hi:5.1f} m/s"
            )
            print(
                f"{'':8s} {'':6s} ends: " + ", ".join(f"{k} {v}" for k, v in sorted(ends.items()))
            )
            if args.dims == 3:
                done = [r for r in flown if not r.get("skipped")]
                print(
                    f"{'':8s} {'':6s} of all {len(done)} flown ({len(flown) - len(done)} set "
                    f"apart not flown): works "
                    f"{sum(r['works'] for r in done) / max(len(done), 1):.1%}, blow-ups "
                    f"{sum(r['blew_up'] is not None for r in done)}"
                )
                if args.classify:
                    causes: dict[str, int] = {}
                    for r in flown:
                        for c in r["envelope_causes"]:
                            what = "turn" if "tightest level turn" in c else c.split(";")[0][:40]
                            causes[what] = causes.get(what, 0) + 1
                    print(f"{'':8s} {'':6s} out-of-reach targets by cause: {causes}")
                inside = [r for r in rs if r["corners_within"]]
                print(
                    f"{'':8s} {'':6s} every corner within the turn radius: {len(inside)} of {n}, "
                    f"works {sum(r['works'] for r in inside) / max(len(inside), 1):.1%}"
                )
            if args.classify:
                bad = [r for r in rs if not r["works"]]
                classify_3d(bad) if args.dims == 3 else classify(bad)
            if args.list:
                for r in rs:
                    print(
                        "   ",
                        r["works"],
                        [round(d, 1) for d in r["misses_m"]],
                        [round(v, 1) for v in r["speed"]],
                        r["targets"],
                        r["blew_up"],
                    )


if __name__ == "__main__":
    sys.exit(main())
