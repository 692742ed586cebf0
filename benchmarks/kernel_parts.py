"""The one-bird bench split into its parts (docs/model.md, "Cost"): the wing table a row, the
kernel a bird-step on it, and ``run_segment`` whole, for each of ``bench.BODIES``.

Prints one JSON line of the best time (ns) of each over ``--repeats``.  Run it alternately
against another checkout for a comparison on a shared machine, e.g.

    PYTHONPATH=/work/main/src NUMBA_CACHE_DIR=/tmp/birdflight-ab-cache \\
        .venv/bin/python benchmarks/kernel_parts.py
    PYTHONPATH=$PWD/src .venv/bin/python benchmarks/kernel_parts.py
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from birdflight.bench import BODIES, _bench_scenario
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import run_segment, warm_up


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=650)
    a = ap.parse_args()
    steps = a.steps
    scns = {b: _bench_scenario(b) for b in BODIES}
    kms = {b: packing.pack(s) for b, s in scns.items()}
    for b in BODIES:
        warm_up(kms[b])
        run_segment(kms[b], K.initial_state(scns[b], 1), np.zeros(1), 0, 0.02, 2, rec_every=2)
    best: dict[str, float] = {}
    for _ in range(a.repeats):
        for b in BODIES:
            km, scn = kms[b], scns[b]
            dt = scn.simulation.dt
            t0 = time.perf_counter()
            tabs = K.wing_tables(km, 0, dt, steps)
            t1 = time.perf_counter()
            st = K.initial_state(scn, 1)
            rec = np.zeros((1, 2, K.record_width(km)))
            status, fail = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
            run = K.simulate6_serial if km.p[K.P_SIXDOF] > 0.5 else K.simulate_serial
            t2 = time.perf_counter()
            run(*km, tabs, st, np.zeros(1), np.ones(1), 0, dt, steps, rec, steps, status, fail)
            t3 = time.perf_counter()
            st = K.initial_state(scn, 1)
            t4 = time.perf_counter()
            run_segment(km, st, np.zeros(1), 0, dt, steps, rec_every=steps)
            t5 = time.perf_counter()
            for part, v in (
                ("table", (t1 - t0) / (steps + 1)),
                ("kernel", (t3 - t2) / steps),
                ("segment", (t5 - t4) / steps),
            ):
                key = f"{b}|{part}"
                best[key] = min(best.get(key, np.inf), v * 1e9)
    print(json.dumps(best))


if __name__ == "__main__":
    main()
