"""The kernel's cost side by side with another checkout (docs/model.md, "Cost").

On a machine shared with other jobs only ratios measured side by side mean anything: this
runs ``bench.throughputs`` (the hand-crafted eagle, planar, 3-D in its plane and banked) and
``bench.time_model`` (S of the three sequences) in fresh processes, alternating between this
checkout and ``--other`` (e.g. the main checkout), ``--rounds`` times, and prints the best of
each with the load average.  Each side compiles into its own Numba cache (``--other-cache``
for the other), so neither reads the other's compiled code.

    .venv/bin/python benchmarks/kernel_ab.py --other /work/main/src [--birds 1] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1] / "src"

CODE = (
    "import json;from birdflight.bench import throughputs, time_model;"
    "r = throughputs({birds}, {steps}, {repeats});"
    "r.update({{m: time_model(m, {repeats})['S'] for m in ('handcrafted', 'moment', 'sweep')}});"
    "print(json.dumps(r))"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--other", required=True, help="the other checkout's src folder")
    ap.add_argument("--other-cache", default="/tmp/birdflight-ab-cache")
    ap.add_argument("--birds", type=int, default=1)
    ap.add_argument("--steps", type=int, default=650)
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    code = CODE.format(birds=a.birds, steps=a.steps, repeats=a.repeats)
    sides = {
        "other": dict(os.environ, PYTHONPATH=a.other, NUMBA_CACHE_DIR=a.other_cache),
        "this": dict(os.environ, PYTHONPATH=str(HERE)),
    }
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in sides}
    for _ in range(a.rounds):
        for side, env in sides.items():
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            runs[side].append(json.loads(out.stdout.strip().splitlines()[-1]))
    for side, rs in runs.items():
        rates = {b: max(r[b] for r in rs) for b in ("planar", "3-D in the plane", "3-D banked")}
        s = {m: min(r[m] for r in rs) for m in ("handcrafted", "moment", "sweep")}
        print(
            f"{side}: "
            + ", ".join(f"{b} {v:,.0f}/s ({rates['planar'] / v:.2f}x)" for b, v in rates.items())
            + "; S "
            + ", ".join(f"{m} {v * 1e3:.2f} ms" for m, v in s.items())
        )
    print("load average", os.getloadavg())


if __name__ == "__main__":
    main()
