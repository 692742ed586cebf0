"""The physics core: pure functions and the compiled kernel (docs/model.md).

Importing it first keys Numba's on-disk cache on the core's sources (``jit.use_keyed_cache``),
so no compiled function is ever loaded from an older version of the code.
"""

from . import jit as _jit

_jit.use_keyed_cache()
