"""The sizes of the flight record's row: what both the scenario's bounds and the kernel need.

A record row is the time, the ``N_STATE`` state variables and the ``N_DIAG`` kernel
diagnostics (then, with the unsteady model, its lag states: ``kernel.record_width``).  The
kernel names each of them (``kernel.S_*``, ``kernel.D_*``, enumerated over these counts, so a
count that disagrees with the names fails at import); ``params`` bounds a flight's steps by
the memory its record takes.  Kept apart so that ``params`` need not import the kernel, which
imports ``params``.
"""

from __future__ import annotations

#: State variables of one bird (``kernel.S_X`` ... ``kernel.S_DEFF``).
N_STATE = 10
#: Diagnostics recorded with each state (``kernel.D_THRUST`` ... ``kernel.D_WING_DRAG``).
N_DIAG = 26
#: Width of a record row without the unsteady model's extra states: t, state, diagnostics.
N_REC = 1 + N_STATE + N_DIAG
