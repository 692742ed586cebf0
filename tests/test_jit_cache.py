"""Numba's on-disk cache is keyed on every source file of the core (core/jit.py), so that an
edit to one stage can never run beside a stale compiled copy of it inlined into another."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba

from birdflight.core import jit
from birdflight.core import kernel as K


def test_the_cache_directory_is_named_by_the_sources() -> None:
    path = Path(numba.config.CACHE_DIR)
    assert path.name == f"numba-{jit.source_key()}"
    # The kernel's compiled functions are cached there, not beside their own source file.
    for f in (K.simulate_bird, K.derivatives, K.air_frame, K.wind_at):
        assert Path(f._cache._cache_path).is_relative_to(path), f


def test_an_edit_to_any_core_file_changes_the_key(tmp_path: Path) -> None:
    copy = tmp_path / "core"
    shutil.copytree(jit.CORE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    key = jit.source_key(copy)
    assert key == jit.source_key(jit.CORE)
    # The case that flew wrong physics: an inlined callee's file edited, its caller's not.
    air = copy / "kernel_air.py"
    air.write_text(air.read_text() + "\n# an edit\n")
    edited = jit.source_key(copy)
    assert edited != key
    (copy / "kernel_new_stage.py").write_text("X = 1\n")
    assert jit.source_key(copy) not in (key, edited)


#: Flights and tunnel runs of each kind, short: after ``compile_part`` of every part they may
#: add no compiled version to any of the functions the kernel's outer modules compile on their
#: own (each is minutes of compiling on a cold cache: a part that misses one, or passes it
#: other argument types than a flight does, leaves it to the first flight).  The helpers
#: written to be inlined are compiled inside their callers; one called from Python as well
#: (``rotation``, ``inertia_tensor``) compiles in a second.
_FLOWS = """
import json
import numba
from birdflight.core import kernel as K, kernel_record, kernel_run, kernel_sixdof, packing
from birdflight.core.flight import fly
from birdflight.core.record import COMPILE_PARTS, compile_part
from birdflight.core.tunnel import tunnel
from birdflight.scenario import load
from tests.conftest import with_

def versions():
    return {
        (m.__name__, name): set(f.signatures)
        for m in (kernel_run, kernel_sixdof, kernel_record)
        for name, f in vars(m).items()
        if isinstance(f, numba.core.registry.CPUDispatcher)
        and f.py_func.__module__ == m.__name__  # its own, not one imported from a stage
        and f.targetoptions.get("inline") != "always"  # a callee, compiled inside its callers
    }

for part in COMPILE_PARTS:
    compile_part(part)
warm = versions()
print("compiled:", json.dumps(sorted(n for (_, n), s in warm.items() if s)))

def short(name, seconds, **sections):
    scn = load(f"scenarios/{name}.toml")
    return with_(scn, simulation={"duration": seconds}, **sections)

for scn in (
    short("eagle_handcrafted", 0.5),
    short("eagle_handcrafted", 0.5, aero={"model": "unsteady"}),
    short("eagle_sweep", 1.0),
    short("eagle_moment", 1.0),
    short("eagle_turns", 1.0),
    short("eagle_turns", 1.0, aero={"model": "unsteady", "added_mass": False}),
):
    f = fly(scn)
    K.stations_of(packing.pack(f.scenario), f.rec)
moment = load("scenarios/eagle_moment.toml")
tunnel(moment, 12.0, 0.05, cycles=1, samples_per_cycle=20, warmup=1)
grew = sorted(n for k, n in warm if versions()[(k, n)] - warm[(k, n)])
print("grew:", json.dumps(grew))
"""


def test_compile_parts_leave_nothing_for_a_flight_to_compile() -> None:
    import json
    import subprocess
    import sys

    from .conftest import ROOT

    run = subprocess.run(
        [sys.executable, "-c", _FLOWS], capture_output=True, text=True, cwd=ROOT, timeout=1800
    )
    assert run.returncode == 0, run.stderr[-3000:]
    lines = {k: json.loads(v) for k, v in (ln.split(": ", 1) for ln in run.stdout.splitlines())}
    # The outer functions (their callees come inside them from the cache, uncompiled here).
    assert {"simulate_serial", "simulate6_serial", "march_held_kept", "evaluate6"} <= set(
        lines["compiled"]
    )
    assert lines["grew"] == [], lines["grew"]


def test_a_flight_knows_whether_its_kernel_is_in_the_cache(tmp_path: Path, monkeypatch) -> None:
    from birdflight.core.params import Scenario
    from birdflight.core.record import compile_part, compiled_for

    planar, three_d = Scenario(), Scenario(simulation={"dynamics": "6dof"})
    compile_part("flight")
    compile_part("flight-3d")
    assert compiled_for(planar) and compiled_for(three_d)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # an empty cache
    assert not compiled_for(planar) and not compiled_for(three_d)


def test_the_compile_command_reports_each_part() -> None:
    from typer.testing import CliRunner

    from birdflight.cli import app
    from birdflight.core.record import COMPILE_PARTS

    res = CliRunner().invoke(app, ["compile", "--jobs", "1"])
    assert res.exit_code == 0, res.output
    for part in COMPILE_PARTS:
        assert f"{part}: " in res.output
    assert f"{len(COMPILE_PARTS)} parts, 1 at a time" in res.output
    assert CliRunner().invoke(app, ["compile", "--jobs", "0"]).exit_code == 2
