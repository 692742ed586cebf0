"""Round trip of the studio: a change to the scenario -> the new flight back, over real HTTP.

    .venv/bin/python benchmarks/studio_roundtrip.py [--repeats 300] [--browser] [--clients 8]

The studio server runs as its own process (``birdflight studio``, as a person starts it) on a
free port of 127.0.0.1.  Each repeat moves a target of the paper's eagle (the moment model,
scenarios/eagle_moment.toml) by a few centimetres, as a drag in the side view does, posts the
scenario to /api/simulate and parses the answer: validation (``scenario.from_dict``), the
targeted simulation, the JSON of the series and the report, HTTP on the loopback, JSON parse.

``--browser`` also measures the whole path inside Chromium (headless, Debian's): from typing a
target's coordinate to the page having drawn the new trail, plots and target report (the
page's own clock, ``performance.now()``; "drawn" is the start of the second animation frame
after the change: the first draws it, and the second begins once that frame was produced,
which in software GL includes the GPU process's work, such as a new bird's texture upload),
and, edits a moment apart, to the page having drawn
the new flight's bird: by the page's own path (the bird held re-animated from animation.bin
when its geometry key is unchanged) and, edit by edit in turn, by a new .glb every time; and
after edits of the bird itself: its mass (the same mesh: the bird held re-animated) and the
span of its hand (a new mesh and skeleton: a new .glb, without its images when the page holds
the textures of the flight's texture key). ``--bird-edits N`` sets how many of each.

The envelope (/api/envelope, core.envelope: the reach region and each target's verdict, which
the page asks for beside every simulation) is timed too: over HTTP alone, a target moved (the
region comes from the server's cache); the simulation's round trip with an envelope request
sent at the same moment, as the page sends them; and with ``--browser`` from typing a target
out of reach (or back), the page quiet, to its verdict drawn beside it, and the page's
change -> drawn with and without its envelope requests.

``--clients N`` (default 8) then loads the server: N clients at once, each posting its own drags
for ``--load-seconds``; it reports simulations per second, the latency of each, and the
server's resident memory before and after (a leak shows as growth that does not level off:
the memory is read after each of ``LOAD_ROUNDS`` rounds).  The server needs its token, which
the benchmark sets (``BIRDFLIGHT_STUDIO_TOKEN``), and the studio's Origin on each POST.
Results are printed and written to out/benchmarks/studio_roundtrip.json.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import copy
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx

from birdflight.studio import chromium as chromium_flags

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios/eagle_moment.toml"
OUT = ROOT / "out/benchmarks/studio_roundtrip.json"
CHROMIUM_ARGS = chromium_flags.ARGS
TOKEN = "benchmark-" + os.urandom(12).hex()
LOAD_ROUNDS = 4


def _headers(url: str) -> dict[str, str]:
    return {"X-Birdflight-Token": TOKEN, "Origin": url}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stats(ms: list[float]) -> dict[str, float]:
    q = statistics.quantiles(ms, n=100, method="inclusive")
    return {
        "n": len(ms),
        "median_ms": round(statistics.median(ms), 2),
        "p95_ms": round(q[94], 2),
        "min_ms": round(min(ms), 2),
        "max_ms": round(max(ms), 2),
    }


def _start_server(
    port: int, src: Path | None = None, start_s: float = 60.0, scenario: Path = SCENARIO
) -> subprocess.Popen[bytes]:
    """The studio of ``scenario`` (the default one) on ``port``, once it answers; ``src``: the
    source tree it runs (PYTHONPATH), else the installed one; ``start_s``: how long it may
    take."""
    cmd = [sys.executable, "-m", "birdflight.cli", "studio", str(scenario), "--port", str(port)]
    env = {**os.environ, "BIRDFLIGHT_STUDIO_TOKEN": TOKEN}
    if src is not None:
        env["PYTHONPATH"] = str(src)
    proc = subprocess.Popen(
        [*cmd, "--no-browser"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env
    )
    deadline = time.time() + start_s
    url = f"http://127.0.0.1:{port}"
    while time.time() < deadline:
        try:
            if (
                httpx.get(f"{url}/api/controls", timeout=1, headers=_headers(url)).status_code
                == 200
            ):
                return proc
        except httpx.HTTPError:
            time.sleep(0.1)
        if proc.poll() is not None:
            raise RuntimeError(
                f"the studio did not start: {proc.stderr.read().decode() if proc.stderr else ''}"
            )
    proc.kill()
    proc.wait(timeout=10)
    raise RuntimeError(f"the studio of {src or 'this install'} did not start within {start_s} s")


def http_round_trip(url: str, repeats: int) -> dict[str, object]:
    with httpx.Client(base_url=url, timeout=30, headers=_headers(url)) as c:
        scn = c.get("/api/initial").json()["scenario"]
        for _ in range(5):  # warm: connection, caches
            c.post("/api/simulate", json={"scenario": scn})
        total, server, sim = [], [], []
        failures = 0
        for k in range(repeats):
            edit = copy.deepcopy(scn)
            x, y = edit["targets"][3]
            edit["targets"][3] = [x, y + 0.01 * (k % 5)]  # a drag: a few cm, every time new
            t0 = time.perf_counter()
            r = c.post("/api/simulate", json={"scenario": edit})
            data = json.loads(r.content)
            total.append((time.perf_counter() - t0) * 1e3)
            if not data["ok"]:
                failures += 1
                continue
            server.append(data["timing"]["server_ms"])
            sim.append(data["timing"]["simulate_ms"])
        # The envelope alone (a target moved: the course is judged again, the region cached),
        # then each simulation with an envelope request sent at the same moment (the page's
        # way), on a second connection.
        env, env_server, with_env, alone = [], [], [], []
        with (
            httpx.Client(base_url=url, timeout=30, headers=_headers(url)) as c2,
            concurrent.futures.ThreadPoolExecutor(1) as pool,
        ):
            c2.post("/api/envelope", json={"scenario": scn})
            for k in range(repeats):
                # P1 moved, every time to a new place: all four legs are judged again (a drag
                # of P4 re-judges its own leg only, the others come from the server's memo).
                edit = copy.deepcopy(scn)
                x, y = edit["targets"][0]
                edit["targets"][0] = [x, y + 0.001 * (k + 1)]
                t0 = time.perf_counter()
                d = json.loads(c2.post("/api/envelope", json={"scenario": edit}).content)
                env.append((time.perf_counter() - t0) * 1e3)
                env_server.append(d["timing"]["server_ms"])
            for k in range(repeats):
                edit = copy.deepcopy(scn)
                x, y = edit["targets"][0]
                edit["targets"][0] = [x, y - 0.001 * (k + 1)]
                t0 = time.perf_counter()

                def flight(body: dict = edit, t0: float = t0) -> float:
                    json.loads(c.post("/api/simulate", json={"scenario": body}).content)
                    return (time.perf_counter() - t0) * 1e3

                side = pool.submit(c2.post, "/api/envelope", json={"scenario": edit})
                time.sleep(0.0005)  # the page sends the envelope first, then the simulation
                with_env.append(flight(edit, t0))
                side.result()
                # And alone, right after (the same load of the machine: it is shared).
                t0 = time.perf_counter()
                alone.append(flight(edit, t0))
        fid = c.post("/api/simulate", json={"scenario": scn}).json()["flight_id"]
        glb = []
        for _ in range(10):
            t0 = time.perf_counter()
            c.get(f"/api/flights/{fid}/flight.glb")
            glb.append((time.perf_counter() - t0) * 1e3)
        # The first request builds it, the rest come from the cache: time fresh builds too.
        fresh = []
        for _ in range(10):
            fid = c.post("/api/simulate", json={"scenario": scn}).json()["flight_id"]
            t0 = time.perf_counter()
            c.get(f"/api/flights/{fid}/flight.glb")
            fresh.append((time.perf_counter() - t0) * 1e3)
    return {
        "round_trip": _stats(total),
        "server_side": _stats(server),
        "simulation": _stats(sim),
        "failed_repeats": failures,
        "envelope": _stats(env),
        "envelope_server_side": _stats(env_server),
        "round_trip_with_envelope": _stats(with_env),
        "round_trip_alone_interleaved": _stats(alone),
        "glb_fresh": _stats(fresh),
        "glb_cached": _stats(glb[1:]),
        "response_bytes": len(r.content),
    }


def _paths(loads: list[str]) -> dict[str, int]:
    """How many of the birds came each way (``birdLoads``: path, textures, prefetched)."""
    return {p: loads.count(p) for p in sorted(set(loads))}


def browser_round_trip(url: str, repeats: int, bird_repeats: int = 0) -> dict[str, object]:
    from playwright.sync_api import sync_playwright

    chromium = chromium_flags.EXECUTABLE
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile,
            executable_path=chromium,
            args=CHROMIUM_ARGS,
            viewport={"width": 1600, "height": 1000},
        )
        page = ctx.new_page()
        page.goto(f"{url}/?token={TOKEN}")
        page.wait_for_function(
            "window.__studio && window.__studio.ready && window.__studio.glbLoaded", timeout=60_000
        )
        page.evaluate("window.__studio.play(false)")
        # With the page's envelope requests (as it ships) and without, edit by edit in turn
        # (the machine's load is shared by both); each edit starts once the last envelope
        # answered, so neither waits for the other's.
        ms, ms_off = page.evaluate(
            """async (repeats) => {
              const s = window.__studio;
              const out = [], off = [];
              const same = () => s.envelope && JSON.stringify(s.envelope.targets) === JSON.stringify(s.scenario().targets);
              for (let k = 0; k < 2 * repeats + 4; k++) {
                const on = k % 2 === 0;
                s.setEnvelopeOn(on);
                const n = s.flights + s.errors;
                const t0 = performance.now();
                const box = document.querySelector('[data-target="3"] input[aria-label="targets[3][1]"]');
                box.value = String(40 + 0.001 * k);
                box.dispatchEvent(new Event('change', { bubbles: true }));
                await s.answered(n);  // trail, targets, plots and report updated
                for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r()));  // drawn, and that frame produced
                if (k >= 4) (on ? out : off).push(performance.now() - t0);
                while (on && !same()) await new Promise((r) => setTimeout(r, 1));
              }
              s.setEnvelopeOn(true);
              return [out, off];
            }""",
            repeats,
        )
        # The new bird after an edit of a target, the two ways in turn, edit by edit: as the
        # page ships ("auto": the bird held re-animated from the flight's animation.bin when its
        # geometry key is unchanged) and the old way (its .glb fetched and parsed every time).
        bird, bird_glb, paths = page.evaluate(
            """async (repeats) => {
              const s = window.__studio;
              const out = [], glb = [], paths = [];
              for (let k = 0; k < 2 * repeats + 4; k++) {
                const auto = k % 2 === 0;
                s.setBirdUpdate(auto ? 'auto' : 'glb');
                const n = s.flights + s.errors;
                const t0 = performance.now();
                const box = document.querySelector('[data-target="3"] input[aria-label="targets[3][1]"]');
                box.value = String(41 + 0.01 * (k % 5));
                box.dispatchEvent(new Event('change', { bubbles: true }));
                await s.answered(n);
                const id = s.flight.flight_id;
                while (s.glbLoaded !== id) await new Promise((r) => setTimeout(r, 2));
                for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r()));  // drawn, and that frame produced
                if (k >= 4) {
                  (auto ? out : glb).push(performance.now() - t0);
                  paths.push(s.birdLoads[s.birdLoads.length - 1].path);
                }
                await new Promise((r) => setTimeout(r, 300));  // one edit at a time, not a drag
              }
              s.setBirdUpdate('auto');
              return [out, glb, paths];
            }""",
            max(5, repeats // 4),
        )
        # Edits of the bird itself, a moment apart: its mass (the mesh, skeleton and textures
        # stay: the flight's geometry key is unchanged, so the bird held is re-animated) and
        # the span of its hand (another mesh and skeleton, the same textures: a new .glb).
        bird_edits = {
            key: page.evaluate(
                """async ([key, values, repeats]) => {
                  const s = window.__studio;
                  const out = [], loads = [];
                  for (let k = 0; k < repeats + 2; k++) {
                    const n = s.flights + s.errors;
                    const t0 = performance.now();
                    const box = document.querySelector(`input[aria-label="${key}"]`);
                    box.value = String(values[k % 2]);
                    box.dispatchEvent(new Event('change', { bubbles: true }));
                    await s.answered(n);
                    const id = s.flight.flight_id;
                    while (s.glbLoaded !== id) await new Promise((r) => setTimeout(r, 2));
                    for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r()));  // drawn, and that frame produced
                    if (k >= 2) {
                      out.push(performance.now() - t0);
                      const b = s.birdLoads[s.birdLoads.length - 1];
                      loads.push([b.path, b.textures || "", b.prefetched ? "prefetched" : ""].join(" ").trim());
                    }
                    await new Promise((r) => setTimeout(r, 300));
                  }
                  return [out, loads];
                }""",
                [key, values, bird_repeats or max(5, repeats // 6)],
            )
            for key, values in (
                ("bird.mass", [4.0, 4.01]),
                ("wing.semispan_primaries", [0.9, 0.91]),
            )
        }
        page.evaluate("window.__studio.setMode('side')")  # where the verdicts are drawn
        verdict = page.evaluate(
            """async (repeats) => {
              const s = window.__studio;
              const out = [];
              const same = () => s.envelope && JSON.stringify(s.envelope.targets) === JSON.stringify(s.scenario().targets);
              for (let k = 0; k < repeats + 2; k++) {
                const far = k % 2 === 0;  // P2 60 m above P1: out of reach; back: within
                const t0 = performance.now();
                const box = document.querySelector('[data-target="1"] input[aria-label="targets[1][1]"]');
                box.value = String(far ? 90 + 0.01 * k : 45 + 0.01 * k);
                box.dispatchEvent(new Event('change', { bubbles: true }));
                const label = () => document.querySelector('#verdicts .verdict-label[data-target="1"]');
                while (!(same() && (far ? label() && !label().hidden : !label() || label().hidden)))
                  await new Promise((r) => setTimeout(r, 1));
                for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r()));  // drawn, and that frame produced
                if (k >= 2) out.push(performance.now() - t0);
                // From a quiet page: the new bird of the last edit loaded and drawn (its first
                // frame compiles its shaders: a few hundred ms of the page's thread here).
                while (!s.idle()) await new Promise((r) => setTimeout(r, 5));
                for (let f = 0; f < 2; f++) await new Promise((r) => requestAnimationFrame(() => r()));
                await new Promise((r) => setTimeout(r, 300));
              }
              return out;
            }""",
            max(10, repeats // 3),
        )
        ctx.close()
    return {
        "change_to_drawn": _stats(ms),
        "change_to_drawn_without_envelope": _stats(ms_off),
        "change_to_bird": _stats(bird),
        "change_to_bird_by_glb": _stats(bird_glb),
        "bird_paths": {p: paths.count(p) for p in sorted(set(paths))},
        "bird_edit_to_bird": _stats(bird_edits["bird.mass"][0]),
        "bird_edit_paths": _paths(bird_edits["bird.mass"][1]),
        "span_edit_to_bird": _stats(bird_edits["wing.semispan_primaries"][0]),
        "span_edit_paths": _paths(bird_edits["wing.semispan_primaries"][1]),
        "change_to_verdict": _stats(verdict),
    }


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return round(int(line.split()[1]) / 1024, 1)
    return float("nan")


def load(url: str, pid: int, clients: int, seconds: float) -> dict[str, object]:
    """``clients`` at once, each dragging its own target for ``seconds`` per round."""
    with httpx.Client(base_url=url, timeout=60, headers=_headers(url)) as c:
        scn = c.get("/api/initial").json()["scenario"]
    lat: list[float] = []
    busy = [0]
    failed = [0]
    lock = threading.Lock()
    rss = [_rss_mb(pid)]
    done = 0
    wall = 0.0

    def one(k: int, until: float) -> int:
        n = 0
        with httpx.Client(base_url=url, timeout=60, headers=_headers(url)) as c:
            while time.perf_counter() < until:
                edit = copy.deepcopy(scn)
                x, y = edit["targets"][3]
                edit["targets"][3] = [x, y + 0.01 * ((n + k) % 7)]
                t0 = time.perf_counter()
                r = c.post("/api/simulate", json={"scenario": edit})
                ms = (time.perf_counter() - t0) * 1e3
                with lock:
                    if r.status_code == 429:
                        busy[0] += 1
                        continue
                    if r.status_code != 200 or not r.json()["ok"]:
                        failed[0] += 1
                        continue
                    lat.append(ms)
                n += 1
        return n

    for _ in range(LOAD_ROUNDS):
        t0 = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(clients) as pool:
            counts = list(pool.map(one, range(clients), [t0 + seconds] * clients))
        wall += time.perf_counter() - t0
        done += sum(counts)
        rss.append(_rss_mb(pid))
    return {
        "clients": clients,
        "seconds": round(wall, 1),
        "simulations": done,
        "simulations_per_s": round(done / wall, 1),
        "latency": _stats(lat) if lat else {},
        "busy_429": busy[0],
        "failed": failed[0],
        "rss_mb_before_and_after_each_round": rss,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=300)
    ap.add_argument("--browser", action="store_true", help="also time the page in Chromium")
    ap.add_argument(
        "--bird-edits",
        type=int,
        default=0,
        help="edits of the mass and of the span (0: repeats/18)",
    )
    ap.add_argument("--clients", type=int, default=8, help="clients at once for the load (0: none)")
    ap.add_argument("--load-seconds", type=float, default=15.0, help="length of each load round")
    args = ap.parse_args()
    port = _free_port()
    proc = _start_server(port)
    url = f"http://127.0.0.1:{port}"
    try:
        result: dict[str, object] = {
            "scenario": str(SCENARIO.relative_to(ROOT)),
            "machine": f"{os.cpu_count()} cores",
            "http": http_round_trip(url, args.repeats),
        }
        if args.browser:
            result["browser"] = browser_round_trip(url, max(20, args.repeats // 3), args.bird_edits)
        if args.clients > 0:
            result["load"] = load(url, proc.pid, args.clients, args.load_seconds)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    http = result["http"]
    assert isinstance(http, dict)
    print(f"studio round trip, {result['scenario']} (moment model), {args.repeats} repeats")
    for name, label in (
        ("round_trip", "POST /api/simulate, answer parsed"),
        ("server_side", "  of which in the server"),
        ("simulation", "  of which the simulation"),
        ("envelope", "POST /api/envelope, P1 moved"),
        ("envelope_server_side", "  of which in the server"),
        ("round_trip_with_envelope", "simulate + envelope sent at once"),
        ("round_trip_alone_interleaved", "  simulate alone, interleaved"),
        ("glb_fresh", "GET flight.glb, built"),
        ("glb_cached", "GET flight.glb, cached"),
    ):
        s = http[name]
        print(
            f"  {label:36s} median {s['median_ms']:7.2f} ms  p95 {s['p95_ms']:7.2f} ms  max {s['max_ms']:7.2f} ms"
        )
    if "browser" in result:
        b = result["browser"]
        assert isinstance(b, dict)
        for key, label in (
            ("change_to_drawn", "in Chromium: change -> drawn"),
            ("change_to_drawn_without_envelope", "  the same, no envelope requests"),
            ("change_to_bird", "in Chromium: change -> new bird"),
            ("change_to_bird_by_glb", "  the same, a .glb every time (old)"),
            ("bird_edit_to_bird", "  bird's mass edited -> its bird"),
            ("span_edit_to_bird", "  hand's span edited -> its new .glb"),
            ("change_to_verdict", "in Chromium: target -> verdict shown"),
        ):
            s = b[key]
            print(
                f"  {label:36s} median {s['median_ms']:7.2f} ms  p95 {s['p95_ms']:7.2f} ms  max {s['max_ms']:7.2f} ms"
            )
        print(f"  mass edits: {b['bird_edit_paths']}; span edits: {b['span_edit_paths']}")
    if "load" in result:
        ld = result["load"]
        assert isinstance(ld, dict)
        lat = ld["latency"]
        print(
            f"  load: {ld['clients']} clients, {ld['simulations']} simulations in {ld['seconds']} s = "
            f"{ld['simulations_per_s']} /s; latency median {lat.get('median_ms')} ms, p95 "
            f"{lat.get('p95_ms')} ms; 429 {ld['busy_429']}, failed {ld['failed']}; server RSS "
            f"{ld['rss_mb_before_and_after_each_round']} MB"
        )
    print(
        f"  response {http['response_bytes']} bytes; failed repeats {http['failed_repeats']}; wrote {OUT.relative_to(ROOT)}"
    )


if __name__ == "__main__":
    main()
