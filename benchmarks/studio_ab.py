"""Two studios side by side in one run: this tree's and another checkout's, edit by edit in turn.

    source scripts/env.sh
    PYTHONPATH=$PWD/src .venv/bin/python benchmarks/studio_ab.py --against /work/main [--edits 20]

The machine is shared: whole runs a minute apart saw the same code's HTTP round trip move from
13 to 35 ms.  Here both servers (``birdflight studio`` with each tree's ``src`` on PYTHONPATH,
so each serves its own page) and both pages (two windows of one headless Chromium) run at
once, and every measurement alternates between them edit by edit, so both see the same load.
The edits and the "drawn" instant are those of ``studio_roundtrip.py --browser``: a target
moved (the change to the trail drawn, and, edits a moment apart, to the new bird drawn), the
bird's mass and the span of its hand (the change to its bird drawn).  Results are printed and
written to out/benchmarks/studio_ab.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
from pathlib import Path

from studio_roundtrip import (
    CHROMIUM_ARGS,
    ROOT,
    SCENARIO,
    TOKEN,
    _free_port,
    _start_server,
    _stats,
)

from birdflight.studio import chromium as chromium_flags

OUT = ROOT / "out/benchmarks/studio_ab.json"
#: Seconds a studio may take to answer after its start (a tree whose kernel changed compiles
#: it into Numba's cache first).
START_S = 300

#: One edit, awaited to its drawing: ``kind`` (the edit), ``k`` (its number).
EDIT = """async ([kind, k]) => {
  const s = window.__studio;
  const frames = async () => { for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r())); };
  const same = () => s.envelope && JSON.stringify(s.envelope.targets) === JSON.stringify(s.scenario().targets);
  const edit = (label, value) => {
    const within = label.startsWith('targets[3]') ? '[data-target="3"] ' : '';
    const box = document.querySelector(`${within}input[aria-label="${label}"]`);
    box.value = String(value);
    box.dispatchEvent(new Event('change', { bubbles: true }));
  };
  const n = s.flights + s.errors;
  const t0 = performance.now();
  if (kind === 'trail') edit('targets[3][1]', 40 + 0.001 * k);
  else if (kind === 'bird') edit('targets[3][1]', 41 + 0.01 * (k % 5));
  else if (kind === 'mass') edit('bird.mass', 4.0 + 0.01 * (k % 2));
  else edit('wing.semispan_primaries', 0.9 + 0.01 * (k % 2));
  await s.answered(n);
  if (kind !== 'trail') {
    const id = s.flight.flight_id;
    while (s.glbLoaded !== id) await new Promise((r) => setTimeout(r, 2));
  }
  await frames();
  const ms = performance.now() - t0;
  const b = s.birdLoads[s.birdLoads.length - 1];
  const how = kind === 'trail' ? '' : [b.path, b.textures || '', b.prefetched ? 'prefetched' : ''].join(' ').trim();
  // The next edit from a quiet page: its envelope answered, its bird loaded (a moment apart).
  while (!same()) await new Promise((r) => setTimeout(r, 1));
  if (kind !== 'trail') {
    while (!s.idle()) await new Promise((r) => setTimeout(r, 5));
    await new Promise((r) => setTimeout(r, 300));
  }
  return [ms, how];
}"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", type=Path, required=True, help="the other checkout (its src/)")
    ap.add_argument("--edits", type=int, default=20, help="edits of each kind, per studio")
    ap.add_argument(
        "--scenario",
        type=Path,
        default=SCENARIO,
        help="the scenario both studios start with (its targets[3] is the one edited)",
    )
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    trees = {"this": ROOT / "src", "against": args.against.resolve() / "src"}
    ports = {name: _free_port() for name in trees}
    procs: dict[str, subprocess.Popen[bytes]] = {}
    out: dict[str, dict[str, object]] = {}
    try:
        for name, src in trees.items():
            procs[name] = _start_server(ports[name], src, START_S, args.scenario.resolve())
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium_flags.EXECUTABLE, args=CHROMIUM_ARGS
            )
            pages = {}
            for name, port in ports.items():
                page = browser.new_context(viewport={"width": 1600, "height": 1000}).new_page()
                page.goto(f"http://127.0.0.1:{port}/?token={TOKEN}")
                page.wait_for_function(
                    "window.__studio && window.__studio.ready && window.__studio.glbLoaded",
                    timeout=60_000,
                )
                page.evaluate("window.__studio.play(false)")
                pages[name] = page
            for kind in ("trail", "bird", "mass", "span"):
                ms: dict[str, list[float]] = {name: [] for name in pages}
                how: dict[str, list[str]] = {name: [] for name in pages}
                for k in range(args.edits + 2):
                    order = list(pages) if k % 2 == 0 else list(pages)[::-1]
                    for name in order:
                        t, path = pages[name].evaluate(EDIT, [kind, k])
                        if k >= 2:  # the first two warm the caches
                            ms[name].append(t)
                            how[name].append(path)
                for name in pages:
                    out.setdefault(name, {})[kind] = {
                        **_stats(ms[name]),
                        "paths": {p: how[name].count(p) for p in sorted(set(how[name]))},
                    }
            browser.close()
    finally:
        for proc in procs.values():
            proc.terminate()
            proc.wait(timeout=10)
    result = {
        "trees": {k: str(v) for k, v in trees.items()},
        "scenario": str(args.scenario),
        "machine": f"{os.cpu_count()} cores",
    }
    result.update(out)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    labels = {
        "trail": "target moved -> trail drawn",
        "bird": "target moved -> new bird drawn",
        "mass": "mass edited -> its bird drawn",
        "span": "hand's span edited -> its bird drawn",
    }
    print(
        f"side by side, {args.scenario.name}, {args.edits} edits of each kind per studio, in turn"
    )
    for kind, label in labels.items():
        for name in trees:
            s = out[name][kind]
            print(
                f"  {label:38s} {name:8s} median {s['median_ms']:7.1f} ms  p95 {s['p95_ms']:7.1f} ms"
                f"  {s['paths'] if kind != 'trail' else ''}"
            )
    print(f"  wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
