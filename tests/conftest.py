from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from birdflight.core.params import Scenario
from birdflight.scenario import load

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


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
