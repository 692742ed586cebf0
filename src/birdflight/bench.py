"""``birdflight bench``: the paper's Table 2 on this machine, and kernel throughput.

S is the simulation's own CPU time (``time.process_time`` around the kernel calls, as the
paper timed its preprocessing); start-up (imports, scenario loading) and JIT compilation or
cache loading are measured apart and reported beside it.  Throughput is bird-steps per wall
second of one kernel call over a batch of identical birds.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

#: The paper's Table 2 (SGI Indigo2, MIPS R4400 250 MHz): S (s), D (s), S/D.
PAPER_TABLE2 = {
    "handcrafted": (21.01, 13.0, 1.616),
    "moment": (97.50, 12.2, 7.992),
    "sweep": (476.82, 17.2, 26.722),
}
SCENARIOS = {
    "handcrafted": "eagle_handcrafted.toml",
    "moment": "eagle_moment.toml",
    "sweep": "eagle_sweep.toml",
}


def scenario_dir() -> Path:
    """The shipped scenarios folder (a source checkout's ``scenarios/``)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "scenarios"
        if (cand / "eagle_handcrafted.toml").is_file():
            return cand
    return Path(str(resources.files("birdflight"))) / "scenarios"


def time_model(model: str, repeats: int) -> dict[str, float] | None:
    """Best-of-``repeats`` S for one shipped scenario; None if it is not shipped or blows up."""
    from .core.flight import FlightError, fly
    from .scenario import load

    path = scenario_dir() / SCENARIOS[model]
    if not path.is_file():
        return None
    t0 = time.perf_counter()
    scn = load(path)
    load_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        first = fly(scn)  # includes the JIT compile or cache load
    except FlightError:
        return None
    first_wall = time.perf_counter() - t0
    best = first.cpu_seconds
    for _ in range(repeats - 1):
        best = min(best, fly(scn).cpu_seconds)
    return {"S": best, "D": first.duration, "load": load_s, "first_wall": first_wall}


def throughput(n_birds: int, steps: int, repeats: int) -> float:
    """Bird-steps per second of the hand-crafted eagle for a batch of ``n_birds``."""
    return throughputs(n_birds, steps, repeats, ("planar",))["planar"]


#: The bodies ``throughputs`` can time: the planar kernel; the 3-D kernel on the same planar
#: flight (no roll, yaw or sideslip: each wing's loads mirror the other's, counted twice);
#: the 3-D kernel banked 10 deg with 2 deg of sideslip (both wings computed); and the same
#: bird under roll control (``control.lateral = "bank"``, holding its 10 deg: the bank servo
#: and the yaw damper set the two wings apart, so each has its own pose and the cg leaves the
#: mid-plane), as every flight a user steers in 3-D is flown.
BODIES = ("planar", "3-D in the plane", "3-D banked", "3-D roll control")


def _bench_scenario(body: str):  # -> Scenario
    from .core.params import DEG
    from .scenario import load

    scn = load(scenario_dir() / SCENARIOS["handcrafted"])
    if body == "planar":
        return scn
    banked = body in ("3-D banked", "3-D roll control")
    initial = {"roll_angle": 10 * DEG, "sideslip_angle": 2 * DEG} if banked else {}
    control = {"lateral": "bank", "bank_angle": 10 * DEG} if body == "3-D roll control" else {}
    return scn.model_copy(
        update={
            "simulation": scn.simulation.model_copy(update={"dynamics": "6dof"}),
            "initial": scn.initial.model_copy(update=initial),
            "control": scn.control.model_copy(update=control),
        }
    )


def throughputs(
    n_birds: int, steps: int, repeats: int, bodies: tuple[str, ...] = BODIES
) -> dict[str, float]:
    """Bird-steps per second of the hand-crafted eagle for a batch of ``n_birds``, for each of
    ``bodies`` (``BODIES``), timed in turn within each repeat (side by side: the machine's
    load falls on all alike); the best repeat of each is kept."""
    from .core import kernel as K
    from .core import packing
    from .core.flight import run_segment, warm_up

    scns = {b: _bench_scenario(b) for b in bodies}
    kms = {b: packing.pack(scn) for b, scn in scns.items()}
    for b, km in kms.items():
        warm_up(km)
        run_segment(km, K.initial_state(scns[b], 1), np.zeros(1), 0, 0.02, 2, rec_every=2)
    best = dict.fromkeys(bodies, np.inf)
    for _ in range(repeats):
        for b in bodies:
            scn = scns[b]
            states = K.initial_state(scn, n_birds)
            t0 = time.perf_counter()
            run_segment(
                kms[b], states, np.zeros(n_birds), 0, scn.simulation.dt, steps, rec_every=steps
            )
            best[b] = min(best[b], time.perf_counter() - t0)
    return {b: n_birds * steps / best[b] for b in bodies}


def run_bench(
    birds: int = 10_000, repeats: int = 5, console: Console | None = None
) -> dict[str, object]:
    console = console or Console()
    import numba

    t0 = time.perf_counter()
    from .core import packing
    from .core.flight import warm_up
    from .scenario import load

    import_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    warm_up(packing.pack(load(scenario_dir() / SCENARIOS["handcrafted"])))
    jit_s = time.perf_counter() - t0

    table = Table(title="Table 2 on this machine (S = simulation CPU time, D = duration)")
    for col in ("model", "S (s)", "D (s)", "S/D", "paper S/D", "speed-up vs paper"):
        table.add_column(col, justify="right")
    results: dict[str, object] = {}
    for model, (_, _, paper_ratio) in PAPER_TABLE2.items():
        r = time_model(model, repeats)
        if r is None:
            table.add_row(
                model, "-", "-", "no flight (missing or blows up)", f"{paper_ratio:.3f}", "-"
            )
            continue
        ratio = r["S"] / r["D"]
        results[model] = {**r, "S/D": ratio}
        table.add_row(
            model,
            f"{r['S']:.4g}",
            f"{r['D']:.1f}",
            f"{ratio:.2e}",
            f"{paper_ratio:.3f}",
            f"{paper_ratio / ratio:,.0f}x",
        )
    console.print(table)

    tp = Table(
        title=f"kernel throughput ({numba.get_num_threads()} threads), the hand-crafted eagle; "
        "cost per bird-step relative to the planar kernel's, timed side by side"
    )
    tp.add_column("birds", justify="right")
    tp.add_column("steps", justify="right")
    tp.add_column("body")
    tp.add_column("bird-steps / s", justify="right")
    tp.add_column("cost / planar", justify="right")
    for n, steps in ((1, 650), (birds, 100)):
        rates = throughputs(n, steps, repeats)
        results[f"bird_steps_per_s_{n}"] = rates["planar"]
        for body, rate in rates.items():
            if body != "planar":
                results[f"bird_steps_per_s_{n}_{body}"] = rate
            tp.add_row(f"{n:,}", str(steps), body, f"{rate:,.0f}", f"{rates['planar'] / rate:.2f}")
    console.print(tp)
    console.print(
        f"start-up: imports {import_s:.2f} s; JIT compile or cache load {jit_s:.2f} s (not in S)"
    )
    results["import_s"], results["jit_s"] = import_s, jit_s
    return results
