"""A flight that leaves the plane, for the tests of the outputs in three dimensions.

The hand-crafted eagle (its keyed body angle) flown with six degrees of freedom from a bank
of ``ROLL`` (right wing down) and its nose ``YAW`` to the right of the heading: the keyed
model holds roll and yaw, so the banked lift pushes the bird to its right (+Z for heading
+1) while it flies, climbs and sinks as in the plane."""

from __future__ import annotations

from typing import Any

from birdflight.core.flight import Flight, fly
from birdflight.core.params import DEG, Scenario

from .conftest import with_

ROLL = 15 * DEG
YAW = -20 * DEG


def banked(scn: Scenario, duration: float, heading: int = 1, **extra: Any) -> Scenario:
    """``scn`` (the hand-crafted eagle) in 3-D, banked ``ROLL`` and yawed ``YAW``."""
    return with_(
        scn,
        simulation={"dynamics": "6dof", "duration": duration},
        initial={"roll_angle": ROLL, "yaw_angle": YAW, "heading": heading},
        **extra,
    )


def banked_flight(scn: Scenario, duration: float, heading: int = 1, **extra: Any) -> Flight:
    return fly(banked(scn, duration, heading, **extra))
