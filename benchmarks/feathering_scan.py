"""The beat's dynamic twist (feathering, docs/model.md O7 item 7) measured: the share each
section needs, the tunnel's forces and outer-wing angles against the share, and level flight.

    .venv/bin/python benchmarks/feathering_scan.py derive scenarios/eagle_handcrafted.toml --body-deg 5
    .venv/bin/python benchmarks/feathering_scan.py tunnel scenarios/pigeon.toml --body-deg 7 \
        --shares 0:0,0:1,0.36:1 --models unsteady,quasi_steady
    .venv/bin/python benchmarks/feathering_scan.py level scenarios/eagle_handcrafted.toml \
        --speeds 10,12,14,15,20,25 --specs quasi_steady:0:0,unsteady:0.33:1

``derive``: in Eq. 9 a section's downstroke angle with feathering is i_g + (1 - kappa) phi (i_g
its twist plus the body angle, phi = -atan(h / (V + V_zeta)) its plunge angle), at or below
the stall angle alpha0 + C_L,max / sigma when kappa >= 1 - (alpha_s - i_g) / phi.  Prints that
bound per station over the middle 70 % of the downstroke at each speed, and the least line
kappa_root + (kappa_tip - kappa_root) s / b above it (s the distance from the shoulder).
``tunnel``: the mean thrust and normal force (N), the outer half's largest angle of attack in
the middle 70 % of the downstroke (deg) and its stalled share over the beat, at 10, 15, 20 m/s.
``level``: ``performance.power_curve``'s trims (angle of attack, effort, power) at each speed.
Minutes at most; not part of ``make test``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from birdflight.core import kernel as K
from birdflight.core.params import Scenario
from birdflight.core.performance import power_curve
from birdflight.core.tunnel import TunnelResult, tunnel
from birdflight.scenario import load

DEG = math.pi / 180.0
MID = (0.15, 0.85)  # the middle 70 % of the downstroke


def variant(path: str, model: str, root: float, tip: float) -> Scenario:
    """The scenario with ``[aero] model`` and the feathering shares replaced."""
    scn = load(path)
    return scn.model_copy(
        update={
            "aero": scn.aero.model_copy(update={"model": model}),
            "beat": scn.beat.model_copy(update={"feathering_root": root, "feathering_tip": tip}),
        }
    )


def span_share(km: K.KernelModel) -> np.ndarray:
    """Each station's distance from the shoulder along the wing over the semispan."""
    st = km.stations
    span_s, span_p = st[st[:, 0] == 0, 1].max(), st[st[:, 0] == 1, 1].max()
    return np.where(st[:, 0] == 0, st[:, 1], span_s + st[:, 1]) / (span_s + span_p)


def stall_angle(scn: Scenario) -> float:
    return scn.aero.zero_lift_angle + scn.aero.max_lift_coefficient / scn.lift_slope


def derive(path: str, body: float, speeds: list[float]) -> None:
    scn = variant(path, "quasi_steady", 0.0, 1.0)  # a share on, to fill the heave columns
    km = K.pack_given(scn)
    n = km.stations.shape[0]
    dist = span_share(km)
    a_s = stall_angle(scn)
    period, d = 1.0 / scn.beat.frequency, scn.beat.downstroke_fraction
    print(f"stall angle {a_s / DEG:.1f} deg; stations at s/b = {np.round(dist, 2)}")
    for v in speeds:
        need = np.zeros(n)
        ubx, uby = -v * math.cos(body), v * math.sin(body)
        for t in np.linspace(MID[0] * d * period, MID[1] * d * period, 60):
            ang, work, twist, pose, wv = K.wing_scratch(n)
            K.wing(
                km.p, km.beat, km.stations, km.phases, km.shoulder, t, km.beat[8], 0.0, 1.0,
                0.0, ang, work, twist, pose, wv,
            )  # fmt: skip
            for j in range(n):
                _, _, vc = K.section_air(pose, j, 0.0, wv[K.W_XCG], wv[K.W_YCG], ubx, uby)
                if vc < K.FEATHER_FLOOR * v:
                    continue
                phi = -math.atan2(pose[j, K.PO_HEAVE], vc)
                if phi > 1e-6:
                    need[j] = max(need[j], 1.0 - (a_s - (pose[j, 15] + body)) / phi)
        need = np.clip(need, 0.0, None)
        best = None
        for k0 in np.linspace(0.0, 1.0, 101):
            for k1 in np.linspace(0.0, 1.0, 101):
                if np.all(k0 + (k1 - k0) * dist >= need - 1e-9) and (
                    best is None or k0 + k1 < best[0] - 1e-12
                ):
                    best = (k0 + k1, k0, k1)
        line = f"root {best[1]:.2f}, tip {best[2]:.2f}" if best else "none in [0, 1]"
        print(f"{v:5.1f} m/s: kappa needed {np.round(need, 2)}; least line {line}")


def outer(res: TunnelResult, km: K.KernelModel, scn: Scenario) -> tuple[float, float]:
    """The outer half's largest downstroke angle (deg) and stalled share over the beat."""
    assert res.station_alpha is not None
    a = res.station_alpha[:, span_share(km) >= 0.5]
    ph = (res.t % res.period) / res.period
    d = scn.beat.downstroke_fraction
    mid = (ph > MID[0] * d) & (ph < MID[1] * d)
    a0, cl = scn.aero.zero_lift_angle, scn.aero.max_lift_coefficient
    return float(a[mid].max()) / DEG, float((scn.lift_slope * np.abs(a - a0) > cl).mean())


def tunnel_table(path: str, body: float, shares: list[tuple[float, float]], models: list[str]):
    print("| model | kappa, shoulder-tip | 10 m/s | 15 m/s | 20 m/s |")
    print("|---|---|---|---|---|")
    for model in models:
        for k0, k1 in shares:
            scn = variant(path, model, k0, k1)
            km = K.pack_given(scn)
            cells = []
            for v in (10.0, 15.0, 20.0):
                r = tunnel(scn, v, body)
                m = r.means()
                hi, stalled = outer(r, km, scn)
                cells.append(
                    f"{m['thrust_N']:.1f} / {m['normal_N']:.1f} / {hi:.0f} / {100 * stalled:.0f} %"
                )
            name = model.replace("_", "-")
            print(f"| {name} | {k0:.2f}-{k1:.2f} | " + " | ".join(cells) + " |", flush=True)


def level(path: str, speeds: list[float], specs: list[str]) -> None:
    v = np.array(speeds)
    for spec in specs:
        model, k0, k1 = spec.split(":")
        pc = power_curve(variant(path, model, float(k0), float(k1)), v)
        cells = [
            f"{s:.0f}: alpha {math.degrees(pc.alpha[i]):.1f} e {pc.effort[i]:.2f} "
            f"P {pc.power[i]:.1f} W"
            if pc.status[i] == "trim"
            else f"{s:.0f}: {pc.status[i]}"
            for i, s in enumerate(v)
        ]
        print(f"{spec}: " + " | ".join(cells), flush=True)


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("derive", "tunnel", "level"))
    ap.add_argument("scenario")
    ap.add_argument("--body-deg", type=float, default=5.0)
    ap.add_argument("--speeds", default="10,15,20")
    ap.add_argument("--shares", default="0:0,0:0.5,0:1,0.5:0.5,1:1", help="root:tip,...")
    ap.add_argument("--models", default="unsteady,quasi_steady")
    ap.add_argument("--specs", default="quasi_steady:0:0,unsteady:0:0", help="model:root:tip,...")
    args = ap.parse_args()
    body = args.body_deg * DEG
    if args.what == "derive":
        derive(args.scenario, body, _floats(args.speeds))
    elif args.what == "tunnel":
        shares = [(float(a), float(b)) for a, b in (s.split(":") for s in args.shares.split(","))]
        tunnel_table(args.scenario, body, shares, args.models.split(","))
    else:
        level(args.scenario, _floats(args.speeds), args.specs.split(","))


if __name__ == "__main__":
    main()
