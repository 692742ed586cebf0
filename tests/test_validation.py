"""Strict, complete scenario validation and the problems a user reads (issue 13, items 2, 4, 5).

Each test feeds text a user could write and checks the structured ``Problem`` (key as written,
line, column, value as written, unit, allowed range in the file's units) or the refusal.
"""

from __future__ import annotations

import math
import pickle
import time
import tracemalloc
import typing
from pathlib import Path

import pytest

from birdflight.core.params import Scenario
from birdflight.scenario import (
    MAX_FILE_BYTES,
    KeyLocator,
    Problem,
    ScenarioError,
    from_dict,
    load,
    loads,
    locate,
)

from .conftest import SCENARIOS

BASE = (SCENARIOS / "eagle_moment.toml").read_text()


def problems_of(text: str, source: str = "s.toml") -> tuple[list[Problem], str]:
    with pytest.raises(ScenarioError) as info:
        loads(text, source)
    err = info.value
    assert err.problems, "a ScenarioError holds at least one problem"
    return err.problems, str(err)


def only(text: str) -> tuple[Problem, str]:
    found, msg = problems_of(text)
    assert len(found) == 1, msg
    return found[0], msg


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


# ---------------------------------------------------------------------------------------------
# The problems' fields


def test_bracket_problem_names_key_line_and_degrees_not_a_dump() -> None:
    text = BASE.replace("bracket_deg = [-45.0, 45.0]", "bracket_deg = [45, -45]")
    p, msg = only(text)
    assert p.key == "control.bracket_deg"
    assert p.line == line_of(text, "bracket_deg") and p.column == 1
    assert p.value == "[45, -45]" and p.unit == "deg"
    assert p.allowed == "[low, high] with low < high"
    assert "0.785" not in msg and "{" not in msg and "model" not in msg  # no internal dump
    assert f"s.toml:{p.line}:1 control.bracket_deg = [45, -45] deg: " in msg


def test_a_limit_reads_in_degrees_and_the_unit_once() -> None:
    p, msg = only("[control]\npath_limit_deg = 100\n")
    assert (p.key, p.value, p.unit, p.line, p.column) == (
        "control.path_limit_deg",
        "100",
        "deg",
        2,
        1,
    )
    assert p.allowed == "more than 0 and at most 90 deg"
    assert "1.57" not in msg
    p, msg = only('[beat]\nfrequency = "6.5 Hz"\n')
    assert p.value == "'6.5 Hz'" and p.unit == "Hz"
    assert "beat.frequency = '6.5 Hz': " in msg and "Hz' Hz" not in msg
    assert p.allowed == "from 0.1 to 100 Hz"


@pytest.mark.parametrize(
    ("text", "key", "value", "allowed"),
    [
        (  # phase order: the later phase's start, not the whole scenario
            "[[phases]]\nstart = 0\n[[phases]]\nmode = 'glide'\nstart = 0.3\n",
            "phases[1].start",
            "0.3",
            "at least 0.6 s",
        ),
        ("[[phases]]\nstart = 1.0\n", "phases[0].start", "1.0", "0 s"),
        (
            "[control]\nbody_angle_deg = [[0, 1], [2, 3], [2, 4]]\n",
            "control.body_angle_deg[2][0]",
            "2",
            "more than 2 s",
        ),
        (
            "[control]\nsweep_limits_deg = [30, 10]\n",
            "control.sweep_limits_deg",
            "[30, 10]",
            "[low, high] with low < high",
        ),
        ("[bird]\nwing_mass_fraction = 0.49\n", "bird.wing_mass_fraction", "0.49", None),
        ("[beat]\nfrequency = 8\n", "beat.twist_change_time", "0.05", "at most 0.025 s"),
    ],
)
def test_checks_across_keys_name_one_key_with_its_value(
    text: str, key: str, value: str, allowed: str | None
) -> None:
    p, msg = only(text)
    assert (p.key, p.value) == (key, value), msg
    if allowed is not None:
        assert p.allowed == allowed
    assert p.line is not None, msg
    assert "{" not in msg and "rad" not in msg


def test_unknown_key_and_angle_without_deg() -> None:
    p, _ = only("[bird]\nname = 1\nmas = 8\n".replace("name = 1\n", ""))
    assert (p.key, p.line, p.message) == ("bird.mas", 2, "unknown key (did you mean mass?)")
    p, _ = only("[initial]\nspeed = 10\nclimb_angle = 0.1\n")
    assert (p.key, p.line, p.value) == ("initial.climb_angle", 3, "0.1")
    assert "degrees" in p.message and "climb_angle_deg" in (p.allowed or "")


def test_message_format_file_line_column() -> None:
    _, msg = problems_of("[bird]\nmass = -2\n[wing]\ncamber = 0.5\n", "bad.toml")
    lines = msg.splitlines()
    assert lines[0] == "bad.toml: invalid scenario (2 problems)"
    assert lines[1] == (
        "  - bad.toml:2:1 bird.mass = -2 kg: below the allowed range; allowed: from 0.001 to 100 kg"
    )
    assert lines[2].startswith("  - bad.toml:4:1 wing.camber = 0.5: above the allowed range")


def test_problems_are_capped_with_a_count() -> None:
    text = "".join(f"[[phases]]\nstart = 'x{i}'\n" for i in range(80))
    with pytest.raises(ScenarioError) as info:
        loads(text)
    err = info.value
    assert len(err.problems) == 50 and err.omitted == 30
    assert str(err).startswith("<scenario>: invalid scenario (80 problems)")
    assert str(err).endswith("  ... and 30 more")
    assert [p.key for p in err.problems[:2]] == ["phases[0].start", "phases[1].start"]


def test_error_pickles_with_its_problems() -> None:
    with pytest.raises(ScenarioError) as info:
        loads("[bird]\nmass = -1\n", "f.toml")
    again = pickle.loads(pickle.dumps(info.value))
    assert isinstance(again, ScenarioError) and isinstance(again, ValueError)
    assert again.problems == info.value.problems and str(again) == str(info.value)
    assert again.source == "f.toml"


# ---------------------------------------------------------------------------------------------
# The key locator


LOCATOR_TEXT = """\
# a comment with key = 1 and [fake]
name = "x # not a comment"
description = '''
[not_a_table]
mass = 3
'''
targets = [
  [1.0, 2.0],   # first
  [3.0, nan],
]
simulation.dt = 0.01

[bird]
  mass = 8.5
tail = { enabled = true, length = 0.3 }
"quoted" = 1

[[phases]]
start = 0.0

[[phases]]
mode = "glide"
start = 5.0
[phases.pose]
sweep_primaries_deg = 10
"""


@pytest.mark.parametrize(
    ("key", "pos"),
    [
        ("name", (2, 1)),
        ("description", (3, 1)),
        ("targets", (7, 1)),
        ("targets[0]", (8, 3)),
        ("targets[1][1]", (9, 9)),
        ("simulation.dt", (11, 1)),
        ("simulation", (11, 1)),
        ("bird", (13, 1)),
        ("bird.mass", (14, 3)),
        ("bird.tail.enabled", (15, 10)),
        ("bird.tail.length", (15, 26)),
        ("bird.quoted", (16, 1)),
        ("phases[0]", (18, 1)),
        ("phases[0].start", (19, 1)),
        ("phases[1].mode", (22, 1)),
        ("phases[1].start", (23, 1)),
        ("phases[1].pose.sweep_primaries_deg", (25, 1)),
        ("not_a_table", None),
        ("mass", None),
        ("fake", None),
    ],
)
def test_locator_finds_keys_in_every_toml_form(key: str, pos: tuple[int, int] | None) -> None:
    assert locate(LOCATOR_TEXT, key) == pos


def test_locator_nearest_and_broken_text() -> None:
    loc = KeyLocator(LOCATOR_TEXT)
    assert loc.nearest("bird.wing_mass_fraction") == (13, 1)  # not written: its table
    assert loc.nearest("control.model") is None
    broken = KeyLocator("a = 1\nb = [1, 2\nc = 3\n")  # stops at the broken array
    assert broken.position("a") == (1, 1) and broken.position("b[1]") == (2, 9)
    assert KeyLocator("x = " + "[" * 5000).position("x") == (1, 1)  # no RecursionError
    assert locate("[bird.tail]\nenabled = true\n", "bird") == (1, 1)  # a table of a header


def test_locator_in_the_problem_of_a_real_file() -> None:
    text = BASE.replace("speed = 20.0", "speed = 200.0")
    p, _ = only(text)
    assert p.key == "initial.speed" and p.line == line_of(text, "speed = 200.0")


# ---------------------------------------------------------------------------------------------
# The file: BOM, broken TOML, empty, size, encoding


def test_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    plain = loads(BASE)
    assert loads("\ufeff" + BASE) == plain
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    assert load(path) == plain
    p, _ = only("\ufeff[bird]\nmass = 0\n")  # positions count from after the mark
    assert (p.line, p.column) == (2, 1)


def test_broken_toml_gives_line_and_column(tmp_path: Path) -> None:
    p, msg = only("[bird]\nmass = = 3\n")
    assert (p.key, p.line, p.column) == ("", 2, 8)
    assert p.message.startswith("broken TOML: ") and "(at line" not in msg
    p, _ = only("[bird]\nmass = [1, 2")
    assert p.line == 2 and p.message.startswith("broken TOML")
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'name = "x"\ndescription = "caf\xe9"\n')
    with pytest.raises(ScenarioError) as info:
        load(path)
    assert info.value.problems[0].line == 2 and "UTF-8" in str(info.value)


def test_a_number_too_long_for_python_is_an_error_not_a_crash() -> None:
    p, _ = only("name = 'x'\n[bird]\nmass = " + "1" * 5000 + "\n")
    assert (p.line, p.column) == (3, 8) and "too long" in p.message
    p, _ = only("[bird]\nmass = " + "1" * 4000 + "\n")
    assert p.key == "bird.mass" and p.value == "an integer of about 4000 digits"


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    p, _ = only("a = " + "[" * 3000 + "]" * 3000 + "\n")
    assert "nested too deeply" in p.message
    deep: typing.Any = 1.0
    for _ in range(3000):
        deep = [deep]
    with pytest.raises(ScenarioError):
        from_dict({"targets": deep})


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "\ufeff"])
def test_empty_file_is_refused(text: str) -> None:
    p, _ = only(text)
    assert p.key == "" and "empty" in p.message
    assert 'name = "..."' in (p.allowed or "")


def test_empty_dictionary_and_a_name_alone_give_the_defaults() -> None:
    assert from_dict({}) == Scenario()
    assert loads('name = "defaults"\n').model_dump() == {
        **Scenario().model_dump(),
        "name": "defaults",
    }


def test_file_over_1_mb_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "huge.toml"
    with path.open("wb") as f:  # 200 MB, sparse: refused from its size alone
        f.truncate(200_000_000)
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"too large \(200,000,000 bytes\)"):
        load(path)
    assert time.perf_counter() - t0 < 0.5
    text = 'name = "x"\n#' + "x" * MAX_FILE_BYTES + "\n"
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError, match="at most 1,000,000 bytes"):
        loads(text)
    assert time.perf_counter() - t0 < 0.5
    assert loads('name = "x"\n#' + "x" * (MAX_FILE_BYTES - 20) + "\n").name == "x"


def test_a_large_bad_file_answers_quickly() -> None:
    text = "targets = [" + ", ".join("[nan, 1]" for _ in range(90_000)) + "]\n"
    assert len(text) < MAX_FILE_BYTES
    t0 = time.perf_counter()
    p, _ = only(text)
    assert time.perf_counter() - t0 < 3.0
    assert p.key == "targets" and "90,000 entries" in p.message


# ---------------------------------------------------------------------------------------------
# Strict numbers


TUPLE_FIELDS = [
    ("[initial]\nposition = [{x}, 20]\n", "initial.position[0]", "m"),
    ("[initial]\nposition = [0, {x}]\n", "initial.position[1]", "m"),
    ("[wind]\nvelocity = [{x}, 0]\n", "wind.velocity[0]", "m/s"),
    ("[wind]\nvelocity = [0, {x}]\n", "wind.velocity[1]", "m/s"),
    ("targets = [[1, 2], [{x}, 3]]\n", "targets[1][0]", "m"),
    ("targets = [[1, {x}]]\n", "targets[0][1]", "m"),
    ("[control]\nbody_angle_deg = [[0, 1], [{x}, 2]]\n", "control.body_angle_deg[1][0]", "s"),
    ("[control]\nbody_angle_deg = [[0, {x}]]\n", "control.body_angle_deg[0][1]", "deg"),
    ("[control]\nbody_angle_deg = {x}\n", "control.body_angle_deg", "deg"),
    ("[control]\nbracket_deg = [{x}, 10]\n", "control.bracket_deg[0]", "deg"),
    ("[control]\nbracket_deg = [-10, {x}]\n", "control.bracket_deg[1]", "deg"),
    ("[control]\nsweep_limits_deg = [{x}, 10]\n", "control.sweep_limits_deg[0]", "deg"),
    ("[control]\nfree_setpoint_deg = {x}\n", "control.free_setpoint_deg", "deg"),
    ("[control]\ncg_shift_limit = {x}\n", "control.cg_shift_limit", "m"),
    ("[simulation]\nmin_altitude = {x}\n", "simulation.min_altitude", "m"),
    ("[atmosphere]\nsea_level_temperature = {x}\n", "atmosphere.sea_level_temperature", "K"),
    ("[beat]\nflap_amplitude_primaries_deg = {x}\n", "beat.flap_amplitude_primaries_deg", "deg"),
]


@pytest.mark.parametrize("x", ["nan", "inf", "-inf", "+nan"])
@pytest.mark.parametrize(("template", "key", "unit"), TUPLE_FIELDS)
def test_nan_and_infinities_are_refused_everywhere(
    template: str, key: str, unit: str, x: str
) -> None:
    p, _ = only(template.format(x=x))
    assert (p.key, p.unit, p.line) == (key, unit, 2 if template.startswith("[") else 1)
    assert p.value == x.lstrip("+")
    assert "finite" in p.message


@pytest.mark.parametrize(
    ("text", "key", "message"),
    [
        ("[initial]\nclimb_angle_deg = true\n", "initial.climb_angle_deg", "a boolean"),
        ('[initial]\nspeed = "20"\n', "initial.speed", "a string"),
        ("[initial]\nheading = true\n", "initial.heading", "a boolean"),
        ('[initial]\nheading = "1"\n', "initial.heading", "not one of"),
        ("[aero]\nstall = 1\n", "aero.stall", "not true or false"),
        ('[aero]\nstall = "yes"\n', "aero.stall", "not true or false"),
        ("[wing]\nsections_primaries = 5.0\n", "wing.sections_primaries", "not a whole number"),
        ("[wing]\nsections_primaries = true\n", "wing.sections_primaries", "a boolean"),
        ('[control]\nbody_angle_deg = "5"\n', "control.body_angle_deg", "not a number"),
        ("[control]\nbody_angle_deg = [[0, true]]\n", "control.body_angle_deg[0][1]", "boolean"),
        ("[control]\nbracket_deg = [false, 10]\n", "control.bracket_deg[0]", "boolean"),
        ("name = 5\n", "name", "not text"),
    ],
)
def test_booleans_and_strings_are_not_numbers(text: str, key: str, message: str) -> None:
    p, _ = only(text)
    assert p.key == key and message in p.message, p


def test_integers_are_fine_for_floats() -> None:
    scn = loads("[initial]\nspeed = 20\nclimb_angle_deg = 5\n[control]\nbracket_deg = [-10, 10]\n")
    assert scn.initial.speed == 20.0 and isinstance(scn.initial.speed, float)
    assert scn.initial.climb_angle == pytest.approx(math.radians(5))
    assert scn.control.bracket == pytest.approx((math.radians(-10), math.radians(10)))


@pytest.mark.parametrize(
    ("text", "key", "allowed"),
    [
        ("[initial]\nbody_angle_deg = 1e300\n", "initial.body_angle_deg", "from -90 to 90 deg"),
        ("[bird]\nmass = 1e300\n", "bird.mass", "from 0.001 to 100 kg"),
        ("[bird]\nmass = 100000000000000000000000\n", "bird.mass", "from 0.001 to 100 kg"),
        ("[initial]\nposition = [1e6, 0]\n", "initial.position[0]", "from -100000 to 100000 m"),
        ("[wind]\nvelocity = [0, 150]\n", "wind.velocity[1]", "from -100 to 100 m/s"),
        ("[atmosphere]\nsea_level_temperature = 1\n", "atmosphere.sea_level_temperature", None),
        ("[beat]\nfrequency = 0.001\n", "beat.frequency", "from 0.1 to 100 Hz"),
        ("[control]\ncg_shift_e = 50\n", "control.cg_shift_e", "from -2 to 2 m"),
        ("[simulation]\ndt = 1e-6\n", "simulation.dt", "from 0.0001 to 0.1 s"),
        ("[simulation]\ndt = 1e-9\n", "simulation.dt", "from 0.0001 to 0.1 s"),
    ],
)
def test_physical_ranges(text: str, key: str, allowed: str | None) -> None:
    p, _ = only(text)
    assert p.key == key
    if allowed:
        assert p.allowed == allowed


def _number_leaves() -> list[tuple[str | int, ...]]:
    """Every number of the scenario (fields, and items of tuple/list fields), as a loc."""
    from pydantic import BaseModel

    out: list[tuple[str | int, ...]] = []

    def models(tp: typing.Any) -> list[type[BaseModel]]:
        found = [tp] if isinstance(tp, type) and issubclass(tp, BaseModel) else []
        for arg in typing.get_args(tp):
            found += models(arg)
        return found

    def walk(model: type[BaseModel], loc: tuple[str | int, ...]) -> None:
        for name, field in model.model_fields.items():
            ann = field.annotation
            text = str(ann)
            sub = models(ann)
            if sub:
                listed = typing.get_origin(ann) is list
                walk(sub[0], (*loc, name, 0) if listed else (*loc, name))
            elif "tuple" in text:
                inner = (0,) * ("list" in text)
                out.extend((*loc, name, *inner, i) for i in range(2))
            elif "float" in text or "int" in text:
                out.append((*loc, name))

    walk(Scenario, ())
    return out


def test_every_number_has_a_lower_and_an_upper_bound() -> None:
    from birdflight.scenario import _where

    leaves = _number_leaves()
    assert len(leaves) > 100 and ("phases", 0, "pose", "twist_primaries") in leaves
    for loc in leaves:
        kinds = {k for k, _ in _where(loc).bounds}
        assert kinds & {"ge", "gt"} and kinds & {"le", "lt"}, loc


# ---------------------------------------------------------------------------------------------
# Bounded runs


def test_too_many_steps_is_refused_before_allocating_with_memory() -> None:
    text = "[simulation]\ndt = 0.0001\nduration = 600\n"
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        p, msg = only(text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t0 < 5 and peak < 50e6
    assert (p.key, p.value, p.line) == ("simulation.dt", "0.0001", 2)
    from birdflight.core.kernel import N_REC

    row = N_REC * 8  # bytes of one recorded step
    assert "6,000,000 steps" in p.message and f"{6e6 * row / 1e9:.3g} GB" in p.message
    assert f"at most 2,000,000 steps ({2e6 * row / 1e6:.3g} MB)" in p.message
    assert p.allowed == "at least 0.0003 s for a 600 s flight, or a shorter duration"
    assert loads("[simulation]\ndt = 0.0003\nduration = 600\n").simulation.steps == 2_000_000


def test_too_few_steps_per_beat_says_how_many_and_which_dt() -> None:
    text = "[beat]\nfrequency = 6.5\ntwist_change_time = 0.02\n[simulation]\ndt = 0.02\n"
    p, msg = only(text)
    assert (p.key, p.value, p.line) == ("simulation.dt", "0.02", 5)
    assert "dt = 0.02 s gives 7.69 steps per 6.5 Hz beat; at least 10 are needed" in p.message
    assert p.allowed == "at most 0.0153 s"
    scn = loads(text.replace("dt = 0.02", "dt = 0.0153"))  # the advice holds
    assert 1 / (scn.beat.frequency * scn.simulation.dt) >= 10


def test_closest_search_trials_are_bounded_like_the_flight() -> None:
    text = (
        "[simulation]\ndt = 0.0001\nduration = 10\n[control]\nmodel = 'moment'\n"
        "search = 'closest'\nsearch_trials = 64\nhorizon = 10\n"
    )
    p, _ = only(text)
    assert (p.key, p.value, p.line) == ("control.search_trials", "64", 7)
    assert "6,400,000 recorded steps a cycle" in p.message and p.allowed == "at most 20"
    assert loads(text.replace("search_trials = 64", "search_trials = 20"))


def test_shipped_scenarios_have_enough_steps_per_beat() -> None:
    for path in SCENARIOS.glob("*.toml"):
        scn = load(path)
        assert 1 / (scn.beat.frequency * scn.simulation.dt) >= 10, path


def test_a_flight_that_would_end_at_its_first_step_is_refused() -> None:
    p, _ = only("[initial]\nposition = [0, 20]\n[simulation]\nmin_altitude = 20\n")
    assert (p.key, p.value, p.line) == ("simulation.min_altitude", "20", 4)
    assert "first step" in p.message and p.allowed == "below 20 m"
    p, _ = only("[simulation]\nduration = 0.01\n")
    assert (p.key, p.value) == ("simulation.duration", "0.01")
    assert "first step" in p.message and p.allowed == "at least dt = 0.02 s"
    assert loads("[initial]\nposition = [0, 20]\n[simulation]\nmin_altitude = 19.9\n")


def test_at_most_1000_targets() -> None:
    def text(n: int) -> str:
        return "targets = [" + ", ".join(f"[{-i}, 30]" for i in range(n)) + "]\n"

    assert len(loads(text(1000)).targets) == 1000
    p, _ = only(text(1001))
    assert p.key == "targets" and p.line == 1
    assert "1,001 entries; at most 1,000" in p.message


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('name = "a\\nb"\n', "name"),
        ('name = "a\\u0007b"\n', "name"),
        ('name = "' + "x" * 201 + '"\n', "name"),
        ('description = "a\\u0000b"\n', "description"),
    ],
)
def test_name_and_description_are_bounded_text(text: str, key: str) -> None:
    p, _ = only(text)
    assert p.key == key


def test_a_description_may_have_lines() -> None:
    assert loads('description = """two\nlines\twith a tab"""\n').description == (
        "two\nlines\twith a tab"
    )


def test_cli_prints_every_problem_with_its_line(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from birdflight.cli import app

    bad = tmp_path / "bad.toml"
    bad.write_text("[initial]\nspeed = true\n[control]\nbracket_deg = [45, -45]\n")
    res = CliRunner().invoke(app, ["fly", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    flat = " ".join(res.output.split())
    assert "bad.toml:2:1 initial.speed = true: a boolean is not a number" in flat


@pytest.mark.parametrize("model", ["[1, 2]", "{ a = 1 }", "3", "true"])
def test_a_control_model_of_the_wrong_type_is_refused_not_crashed_on(model: str) -> None:
    """The model's default search is chosen before validation: a model that is not even a
    string must still reach the validation (found by the fuzz benchmark: a TypeError)."""
    with pytest.raises(ScenarioError) as err:
        loads(f"[control]\nmodel = {model}\n", "m.toml")
    assert err.value.problems[0].key == "control.model"
