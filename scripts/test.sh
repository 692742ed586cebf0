#!/usr/bin/env bash
# Lint, type-check and test. Runs every step, then fails if any step failed.
# Expects scripts/setup.sh full to have run. Extra args go to pytest.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/env.sh

failed=()
step() {
  local name="$1"; shift
  printf '\n=== %s: %s\n' "$name" "$*"
  "$@" || failed+=("$name(rc=$?)")
}

step ruff-check  .venv/bin/ruff check src tests
step ruff-format .venv/bin/ruff format --check src tests
step mypy        .venv/bin/mypy
# The kernel compiled first, its parts side by side: a fresh clone's cache is empty, and the
# tests that first needed each part compiled it, one after another (about 9 of 18 minutes).
step compile     .venv/bin/birdflight compile
step pytest      .venv/bin/pytest -q "$@"   # exit 5 (no tests collected) counts as failure

if ((${#failed[@]})); then
  printf '\ntest.sh: FAILED: %s\n' "${failed[*]}" >&2
  exit 1
fi
printf '\ntest.sh: all checks passed\n'
