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
