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
