"""A scenario packed for the kernel, with the values the scenario leaves to the bird derived.

``kernel.pack_given`` packs the scenario's own values.  The sweep model's derived values (L of
Eq. 14 when ``cg_shift_limit`` is absent, and under energy control the attitude loop's gains
and the sweep's stops) come from flying the bird in the kernel (``sweep_attitude.complete``),
so they are filled in here, a layer above both: the kernel imports nothing built on it.  So
are the bank servo's gains of a 3-D flight (``roll_control.complete``, from the 3-D tunnel).
"""

from __future__ import annotations

from . import kernel as K
from . import roll_control
from .params import Scenario
from .sweep_attitude import complete


def pack(scn: Scenario) -> K.KernelModel:
    """Pack a validated scenario into kernel arrays: ``kernel.pack_given``, then, for the sweep
    model, its derived values (``sweep_attitude.complete``)."""
    km = K.pack_given(scn)
    if scn.control.model == "sweep":
        complete(scn, km)
    if scn.simulation.dynamics == "6dof" and scn.control.lateral != "off":
        roll_control.complete(scn, km)  # the bank servo's gains (core/roll_control.py)
    return km
