"""The compiler flags of every compiled function of the core.

Fast-math lets LLVM reorder and contract floating-point arithmetic: without it the kernel
takes 4-5 % longer, and full fast-math is within 1 % of the flags below (benchmarks/
fastmath_flags.py, the kernel alone, measured side by side).  Two of its flags are left out on purpose: ``nnan`` and ``ninf``
let the compiler assume that no value is ever NaN or infinite, and so delete the kernel's own
``math.isfinite`` guard on the state, which is how a blown-up flight is caught.

Numba's on-disk cache checks only the source file of each compiled function, so a caller
keeps its compiled copy of an inlined callee, or of these flags, after that other file
changes: an update would fly the old physics.  ``use_keyed_cache`` (called by
``birdflight/core/__init__.py``, before any function is compiled) therefore points Numba's
cache at a directory named by a hash of every source file of the core: any edit, or another
Numba, starts a fresh cache, and stale entries are never read.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

CORE = Path(__file__).resolve().parent


def source_key(folder: Path = CORE) -> str:
    """A hash of the names and bytes of the ``*.py`` files in ``folder`` and of Numba's
    version: what a compiled function of the core can depend on."""
    import numba

    h = hashlib.sha256(numba.__version__.encode())
    for f in sorted(folder.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def use_keyed_cache() -> Path:
    """Set ``numba.config.CACHE_DIR`` to ``<base>/numba-<source_key()>`` and return it.

    The base is ``$NUMBA_CACHE_DIR`` when set, else the core's ``__pycache__`` when writable,
    else ``$XDG_CACHE_HOME/birdflight`` (``~/.cache/birdflight``).  In the core's own
    ``__pycache__`` the caches of older sources are deleted."""
    import shutil

    import numba

    own = CORE / "__pycache__"
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        try:
            own.mkdir(exist_ok=True)
            writable = os.access(own, os.W_OK)
        except OSError:
            writable = False
        xdg = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        base = own if writable else xdg / "birdflight"
    path = base / f"numba-{source_key()}"
    if base == own:
        for old in own.glob("numba-*"):
            if old != path:
                shutil.rmtree(old, ignore_errors=True)
    numba.config.CACHE_DIR = str(path)  # type: ignore[attr-defined]
    return path


def in_cache(function: str) -> bool:
    """Whether the cache holds a compiled copy of the core's ``function`` ("module.name", as
    Numba names its index files; a copy for other argument types still compiles anew)."""
    import numba

    cache = Path(numba.config.CACHE_DIR)  # type: ignore[attr-defined]
    return any(cache.glob(f"*/{function}-*.nbi"))


#: LLVM fast-math flags: reciprocals, contraction into FMA, approximate functions,
#: reassociation.  Never "no NaN" or "no infinity" (see above), and not "no signed zeros"
#: either: measured with Numba 0.6x/LLVM, nsz together with reassoc also folds the isfinite
#: test away (tests/test_failure.py shows the guard firing, compiled).
FASTMATH = {"arcp", "contract", "afn", "reassoc"}  # a set: Numba takes no frozenset


def _borrow_typer():  # pragma: no cover - built once below
    """The ``borrow`` intrinsic (a function so its imports stay out of the module's top)."""
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    @intrinsic
    def borrow(typingctx, arr):
        """A view of ``arr`` that carries no reference count (meminfo and parent null).

        Every array a compiled function binds anew (an inlined callee's argument, a row of a
        table) costs Numba an atomic increment and decrement of its reference count, which
        its pruning pass removes only where they meet within simple control flow.  In the
        kernel's step loop most of them are left: about 97 atomic operations a planar
        bird-step, half its time (docs/model.md, "Cost").  A view without a meminfo makes
        them tests of a null pointer.  The caller must keep ``arr`` itself alive for as
        long as the view is used (a function's arguments are, for its whole call)."""
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, signature, args):
            src = context.make_array(arr)(context, builder, value=args[0])
            out = context.make_array(arr)(context, builder)
            out.meminfo = cgutils.get_null_value(out.meminfo.type)
            out.parent = cgutils.get_null_value(out.parent.type)
            out.nitems = src.nitems
            out.itemsize = src.itemsize
            out.data = src.data
            out.shape = src.shape
            out.strides = src.strides
            return out._getvalue()

        return arr(arr), codegen

    return borrow


def _borrow_python(arr: Any) -> Any:
    """``borrow`` without the compiler (``NUMBA_DISABLE_JIT``): the array itself."""
    return arr


def _jit_disabled() -> bool:
    from numba.core import config

    return bool(config.DISABLE_JIT)  # type: ignore[attr-defined]


borrow = _borrow_python if _jit_disabled() else _borrow_typer()


def _keep():  # pragma: no cover - built once below
    from numba import njit

    @njit(cache=True, inline="never")
    def keep(arr):
        """A use of ``arr`` that does nothing: placed after the last use of a ``borrow``ed
        view of a scratch array, it keeps Numba from freeing the array before that."""
        return arr.shape[0]

    return keep


keep = _keep()
