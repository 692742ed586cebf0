"""Fuzz: mutated shipped scenarios never crash `birdflight fly`, never hang, never write a
non-finite number (tests/fuzzing.py says what each outcome must look like).

The benchmark benchmarks/fuzz_scenarios.py runs thousands of the same cases and prints the
counts; here hypothesis draws a few dozen per run (the seed is hypothesis's own)."""

from __future__ import annotations

import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .fuzzing import KINDS, make_case, run_case


@pytest.fixture(scope="module", autouse=True)
def _kernel_compiled() -> None:
    """Every part of the kernel compiled (or loaded from the cache) before the cases: their
    time limit catches a flight that hangs, and on an empty cache the first case would spend
    it compiling (1-2 minutes a part; `make test` compiles them before pytest)."""
    from birdflight.core.record import COMPILE_PARTS, compile_part

    for part in COMPILE_PARTS:
        compile_part(part)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=False,
)
@given(seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_a_mutated_scenario_is_flown_refused_or_named_as_a_blow_up(seed: int) -> None:
    case = make_case(random.Random(seed))
    outcome, detail = run_case(case, limit=120)
    assert outcome in ("ok", "refused", "blow-up"), f"{case.label()}: {outcome}: {detail}"


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_of_mutation_is_handled(kind: str) -> None:
    """One case of each kind, so that no kind goes untried in a run."""
    rng = random.Random(kind)
    for _ in range(200):
        case = make_case(rng)
        if case.kind == kind:
            break
    assert case.kind == kind
    outcome, detail = run_case(case, limit=120)
    assert outcome in ("ok", "refused", "blow-up"), f"{case.label()}: {outcome}: {detail}"


def test_a_start_the_first_step_cannot_leave_is_refused() -> None:
    """Found by the fuzz test (seed 2385): the Harris' hawk started 1e-9 m above the ground
    sinks below it in its first step, so the flight has one row and nothing to write.  That
    was reported as "None; nothing was flown" with exit 1; it is a refusal of the start, naming
    the key and what is allowed, and nothing is written."""
    case = make_case(random.Random(2385))
    assert case.label() == "harris_hawk.toml:replace:initial.position[1]"
    outcome, detail = run_case(case, limit=120)
    assert outcome == "refused", detail
    import tempfile
    from pathlib import Path

    from typer.testing import CliRunner

    from birdflight.cli import app

    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "case.toml", Path(tmp) / "out"
        path.write_bytes(case.data)
        res = CliRunner().invoke(app, ["fly", str(path), "--out", str(out)])
        text = " ".join(res.output.split())
        assert res.exit_code == 2 and not out.exists()
        assert "initial.position[1] = 1e-09 m" in text and "first step" in text, text
        assert "allowed:" in text and "None" not in text, text
    # The studio refuses it the same way, an answer about the scenario, not a one-row flight.
    import tomllib

    from birdflight.studio import service

    with pytest.raises(service.StudioError) as refused:
        service.Service().simulate(tomllib.loads(case.data.decode()))
    err = refused.value
    assert (err.status, err.error.kind) == (200, "scenario")
    assert (
        "initial.position[1] = 1e-09 m" in err.error.message and "first step" in err.error.message
    )
    assert [p.key for p in err.error.problems] == ["initial.position[1]"]
