"""A scenario packed for the kernel, with the values the scenario leaves to the bird derived.

``kernel.pack_given`` packs the scenario's own values.  The sweep model's derived values (L of
Eq. 14 when ``cg_shift_limit`` is absent, and under energy control the attitude loop's gains
and the sweep's stops) come from flying the bird in the kernel (``sweep_attitude.complete``),
so they are filled in here, a layer above both: the kernel imports nothing built on it.
"""

from __future__ import annotations

from . import kernel as K
from .params import Scenario
from .sweep_attitude import complete


def pack(scn: Scenario) -> K.KernelModel:
    """Pack a validated scenario into kernel arrays: ``kernel.pack_given``, then, for the sweep
    model, its derived values (``sweep_attitude.complete``)."""
    km = K.pack_given(scn)
    if scn.control.model == "sweep":
        complete(scn, km)
    return km
