"""Scenario files: loading, round trip, and the errors a user reads for bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.scenario import ScenarioError, dumps, load, loads

from .conftest import SCENARIOS

BASE = (SCENARIOS / "eagle_handcrafted.toml").read_text()


def test_shipped_scenarios_load() -> None:
    for path in SCENARIOS.glob("*.toml"):
        scn = load(path)
        assert scn.simulation.dt > 0, path


def test_degrees_in_the_file_radians_inside() -> None:
    scn = loads("[beat]\ndihedral_secondaries_init_deg = 55\n[control]\nbody_angle_deg = 5\n")
    assert scn.beat.dihedral_secondaries_init == pytest.approx(math.radians(55))
    assert scn.control.body_angle == [(0.0, pytest.approx(math.radians(5)))]


def test_round_trip_through_toml(handcrafted) -> None:
    again = loads(dumps(handcrafted))
    a, b = again.model_dump(), handcrafted.model_dump()
    assert a.keys() == b.keys()
    assert dumps(again) == dumps(handcrafted)


@pytest.mark.parametrize(
    ("text", "patterns"),
    [
        ("[bird]\nmas = 8.5\n", [":2:1 bird.mas = 8.5", "unknown key", "did you mean mass?"]),
        # Equally close keys are all named: the fuzzer renamed [wind] to [win], and only wing
        # was suggested.
        ("[win]\nvelocity = [1.0, 0.0]\n", [":1:1 win", "did you mean wind or wing?"]),
        ("[bird]\nmass = 'heavy'\n", ["bird.mass = 'heavy':", "not a number", "to 100 kg"]),
        (
            "[bird]\nmass = -2.0\n",
            ["bird.mass = -2.0 kg", "below", "allowed: from 0.001 to 100 kg"],
        ),
        (
            "[wing]\ntaper_primaries = 1.3\n",
            ["wing.taper_primaries = 1.3:", "above", "allowed: more than 0 and at most 1"],
        ),
        ("[simulation]\ndt = 0.0\n", ["simulation.dt = 0.0 s", "allowed: from 0.0001 to 0.1 s"]),
        (
            "targets = [[1.0, 2.0], [3.0]]\n",
            [":1:24 targets[1] = [3.0] m", "has 1 number;", "allowed: [X, Y] or [X, Y, Z] in m"],
        ),
        (
            "targets = [[1.0, 2.0, 3.0, 4.0]]\n",
            ["targets[0] = [1.0, 2.0, 3.0, 4.0] m: has 4 numbers; allowed: [X, Y] or [X, Y, Z]"],
        ),
        (
            "targets = [1.0, 2.0]\n",
            [":1:12 targets[0] = 1.0", "not a list", "targets = [[X, Y, Z], ...]"],
        ),
        (
            "[beat]\ndihedral_secondaries_init_deg = 120\n",
            ["beat.dihedral_secondaries_init_deg = 120 deg", "allowed: from -90 to 90 deg"],
        ),
        (
            "[beat]\ndihedral_secondaries_init = 0.5\n",
            ["is an angle", "dihedral_secondaries_init_deg"],
        ),
        ("[bird\nmass = 3\n", ["bad.toml:1:6 broken TOML"]),
    ],
)
def test_bad_input_names_file_key_value_unit_and_range(
    tmp_path: Path, text: str, patterns: list[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load(path)
    msg = str(info.value)
    assert str(path) in msg
    for p in patterns:
        assert p in msg, (p, msg)


def test_cli_exit_code_2_and_no_output_on_bad_input(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[wing]\ntaper_secondaries = 2\n")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["fly", str(bad), "--out", str(out)])
    assert res.exit_code == 2
    assert "wing.taper_secondaries = 2" in res.output
    assert not out.exists() or not any(out.iterdir())


def test_cli_missing_file(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["fly", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]
    )
    assert res.exit_code == 2
    assert "no such scenario file" in res.output


def test_glb_without_the_render_extra_fails_before_writing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A core install has no glTF writer: `fly --glb` says which extra to install, exit 2,
    before simulating, and leaves no output folder behind."""
    import sys

    monkeypatch.setitem(sys.modules, "pygltflib", None)  # import pygltflib -> ImportError
    out = tmp_path / "new" / "moment"
    res = CliRunner().invoke(
        app, ["fly", str(SCENARIOS / "eagle_moment.toml"), "--out", str(out), "--glb"]
    )
    assert res.exit_code == 2
    assert "--glb needs the 'render' extra" in res.output and "setup.sh full" in res.output
    assert not (tmp_path / "new").exists()


def test_a_failed_write_removes_the_folders_it_created(tmp_path: Path) -> None:
    from birdflight.export.atomic import atomic_dir

    target = tmp_path / "a" / "b"
    with pytest.raises(RuntimeError), atomic_dir(target) as stage:
        (stage / "half.csv").write_text("x")
        raise RuntimeError("disk full")
    assert not (tmp_path / "a").exists()
    kept = tmp_path / "kept"
    (kept / "old.csv").parent.mkdir()
    (kept / "old.csv").write_text("old")
    with pytest.raises(RuntimeError), atomic_dir(kept) as stage:
        (stage / "old.csv").write_text("new, half")
        raise RuntimeError("disk full")
    assert sorted(p.name for p in kept.iterdir()) == ["old.csv"]
    assert (kept / "old.csv").read_text() == "old"


def test_fly_writes_the_flight_folder(tmp_path: Path) -> None:
    import csv
    import json

    from birdflight.export.tables import CSV_COLUMNS

    out = tmp_path / "hc"
    res = CliRunner().invoke(
        app, ["fly", str(SCENARIOS / "eagle_handcrafted.toml"), "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "handcrafted"
    assert summary["duration_s"] == pytest.approx(13.0)
    assert 5.0 <= summary["speed_min_mps"] and summary["speed_max_mps"] <= 25.0
    assert summary["cpu_per_simulated_second"] == pytest.approx(summary["cpu_seconds"] / 13.0)
    rows = list(csv.reader((out / "trajectory.csv").open()))
    assert rows[0] == CSV_COLUMNS
    assert len(rows) == 1 + 651
    assert {r[CSV_COLUMNS.index("stroke")] for r in rows[1:]} == {"down", "up", "none"}
    assert {r[CSV_COLUMNS.index("phase")] for r in rows[1:]} == {"flap", "glide", "dive", "land"}
    assert (out / "trajectory.png").stat().st_size > 10_000
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging leftovers


def test_tunnel_cli(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app,
        [
            "tunnel",
            str(SCENARIOS / "eagle_handcrafted.toml"),
            "--speed",
            "10",
            "--body-angle-deg",
            "5",
            "--cycles",
            "3",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "thrust (N)" in res.output
    assert (tmp_path / "tunnel.csv").read_text().count("\n") == 1 + 600
    bad = CliRunner().invoke(
        app, ["tunnel", str(SCENARIOS / "eagle_handcrafted.toml"), "--speed", "-3"]
    )
    assert bad.exit_code == 2 and "--speed = -3.0 m/s" in bad.output


def test_core_imports_no_io_or_rendering_libraries() -> None:
    import subprocess
    import sys

    code = "import sys, birdflight.core.flight, birdflight.core.tunnel, birdflight.core.kernel; print(sorted(m for m in ('matplotlib','pyvista','pygltflib','starlette','uvicorn','vtk','typer','rich') if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"


def test_scenario_reference_doc_is_current() -> None:
    from birdflight.scenario import reference

    from .conftest import ROOT

    assert (ROOT / "docs" / "scenario.md").read_text() == reference(), "regenerate docs/scenario.md"


def test_sweep_scenario_tumbles_without_tail_and_stops() -> None:
    """The reason for the two additions, kept as a regression: the paper's model alone tumbles."""
    from birdflight.core.flight import FlightError, fly
    from birdflight.scenario import from_dict, to_dict

    d = to_dict(load(SCENARIOS / "eagle_sweep.toml"))
    d["bird"]["tail"]["enabled"] = False
    d["control"].pop("sweep_limits_deg", None)
    with pytest.raises(FlightError, match="tumbled"):
        fly(from_dict(d))
