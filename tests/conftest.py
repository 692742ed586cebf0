from __future__ import annotations

import importlib.util
import math
import random
import shutil
from fnmatch import fnmatch
from pathlib import Path

import pytest

from birdflight.core.params import Pose, Scenario
from birdflight.scenario import load

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

#: The optional extras (pyproject.toml) and the modules each provides.  After the README's first
#: command alone (`bash scripts/setup.sh core`: the dev extra only) the tests that need one are
#: skipped, each with this reason, and every other test runs.
EXTRA_MODULES = {
    "render": ("pygltflib", "pyvista", "imageio_ffmpeg"),
    "studio": ("starlette", "uvicorn"),
}
EXTRA_HINT = {
    extra: f"the {extra} extra ({', '.join(mods)}; `bash scripts/setup.sh full` installs it)"
    for extra, mods in EXTRA_MODULES.items()
}
#: Test modules (name patterns) that import an extra at module level: every studio test module
#: imports the server, which imports uvicorn and starlette.
MODULE_NEEDS = {"test_studio*.py": "studio"}


def missing_modules(extra: str) -> list[str]:
    return [m for m in EXTRA_MODULES[extra] if importlib.util.find_spec(m) is None]


class _NeedsExtra(pytest.Module):
    """A test module skipped whole, before its import, because an extra is missing."""

    reason = ""

    def collect(self):  # type: ignore[no-untyped-def]
        pytest.skip(self.reason, allow_module_level=True)


def pytest_pycollect_makemodule(
    module_path: Path, parent: pytest.Collector
) -> pytest.Module | None:
    extra = next((x for pat, x in MODULE_NEEDS.items() if fnmatch(module_path.name, pat)), None)
    if extra is None or not (missing := missing_modules(extra)):
        return None
    mod = _NeedsExtra.from_parent(parent, path=module_path)
    mod.reason = f"needs {EXTRA_HINT[extra]}; missing: {', '.join(missing)}"
    return mod


@pytest.fixture(scope="session")
def handcrafted() -> Scenario:
    return load(SCENARIOS / "eagle_handcrafted.toml")


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding copies of the shipped scenarios: the studio tests' only root, fresh for
    each test module."""
    folder = tmp_path_factory.mktemp("studio-root")
    shutil.copytree(SCENARIOS, folder / "scenarios")
    return folder


#: A flat, unswept, untwisted wing held still: the rigid wing of the analytic cases.
FLAT = Pose(
    dihedral_secondaries=0,
    dihedral_primaries=0,
    sweep_secondaries=0,
    sweep_primaries=0,
    twist_secondaries=0,
    twist_primaries=0,
)

#: Aerodynamics that give no force at all (no lift slope to speak of, no drag): with it a bird
#: flies the ballistic parabola whatever its wings and steering do.  (The air itself cannot be
#: removed: a scenario's density is bounded below.)
NO_AIR = {
    "lift_slope": 1e-12,
    "profile_drag": 0.0,
    "stall": False,
    "induced_drag": False,
    "body_drag": False,
}


def with_(scn: Scenario, **sections: dict) -> Scenario:
    """A copy of ``scn`` with fields of its sections replaced: with_(s, simulation={"dt": 0.01})."""
    update = {}
    for name, fields in sections.items():
        current = getattr(scn, name)
        update[name] = (
            current.model_copy(update=fields) if hasattr(current, "model_copy") else fields
        )
    return Scenario.model_validate(
        {
            **scn.model_dump(),
            **{k: (v.model_dump() if hasattr(v, "model_dump") else v) for k, v in update.items()},
        }
    )


def random_course(base: Scenario, seed: int, angle: float) -> list[tuple[float, float]]:
    """3-4 targets, the first 40-70 m ahead of the start, each next one 20-45 m further, every
    leg climbing or descending at an angle drawn from +-``angle`` deg (the draw of
    benchmarks/user_courses.py)."""
    x, y = base.initial.position
    h = base.initial.heading
    rng = random.Random(seed)
    targets = []
    for k in range(rng.choice([3, 4])):
        d = rng.uniform(40.0, 70.0) if k == 0 else rng.uniform(20.0, 45.0)
        x, y = x + h * d, y + d * math.tan(math.radians(rng.uniform(-angle, angle)))
        targets.append((x, y))
    return targets
