"""What the kernel's fast-math flags cost: the shipped flags against full fast-math and none.

Each variant runs in its own process with its own Numba cache (the flags are read when the
kernel compiles) and times the kernel alone (10 birds, 100 steps of each scenario); the
variants take turns, round after round, so that a busy machine slows them alike; the figure is
each variant's best time over the rounds, as a ratio to the shipped flags.  Full fast-math ("fast") is what the kernel used before it was found to delete the
isfinite guard (issue 13); it is measured here only as the reference it gave up.

    .venv/bin/python benchmarks/fastmath_flags.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

VARIANTS = {
    "shipped": None,  # birdflight.core.jit.FASTMATH as it is
    "fast (all flags)": ["fast"],
    "none": [],
}

CHILD = r"""
import json, sys, time
import numpy as np
import birdflight.core.jit as jit
flags = json.loads(sys.argv[1])
if flags is not None:
    jit.FASTMATH.clear(); jit.FASTMATH.update(flags)
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import run_segment
from birdflight.scenario import load
out = {}
for name in ("eagle_handcrafted", "eagle_sweep"):
    scn = load(f"scenarios/{name}.toml")
    km = packing.pack(scn)
    start = K.initial_state(scn, 10)
    sp = np.full(10, 0.3)
    run_segment(km, start.copy(), sp, 0, scn.simulation.dt, 100)  # compile
    best = 1e9
    for _ in range(20):  # the kernel alone: 10 birds, 100 steps
        st = start.copy()
        t0 = time.perf_counter()
        run_segment(km, st, sp, 0, scn.simulation.dt, 100)
        best = min(best, time.perf_counter() - t0)
    out[name] = best
print(json.dumps(out))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    caches = {v: tempfile.mkdtemp(prefix="nbcache-") for v in VARIANTS}
    best: dict[str, dict[str, float]] = {v: {} for v in VARIANTS}
    for r in range(args.rounds):
        for v, flags in VARIANTS.items():
            env = dict(os.environ, NUMBA_CACHE_DIR=caches[v])
            res = subprocess.run(
                [sys.executable, "-c", CHILD, json.dumps(flags)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            for k, t in json.loads(res.stdout).items():
                best[v][k] = min(best[v].get(k, float("inf")), t)
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    ref = best["shipped"]
    print(
        f"{'variant':18s} {'hand-crafted (ms)':>18s} {'sweep (ms)':>11s}  time / shipped  (1,000 bird-steps)"
    )
    for v, b in best.items():
        ratio = " / ".join(f"{b[k] / ref[k]:.3f}" for k in ref)
        print(
            f"{v:18s} {b['eagle_handcrafted'] * 1e3:18.3f} {b['eagle_sweep'] * 1e3:11.3f}  {ratio}"
        )


if __name__ == "__main__":
    main()
