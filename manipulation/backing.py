"""What lies under a thin food where a tine presses on it: does it yield enough to be pierced?

A bulky piece is its own backing: a tine tip pressed into it has tissue all round to fail
into. A leaf is a lamina 0.2-0.6 mm thick. Pressed against a support, it is perforated only
if the support yields under the tip by at least the lamina's thickness at the force that
perforates it; otherwise the tip squeezes the lamina against the support and stops on it
(the fork pins the leaf). A glazed plate does not yield at all; a loose bed of lettuce
leaves yields millimetres. The indentation is Boussinesq's for a rigid flat punch of
radius a on an elastic half-space, delta = F (1 - nu^2) / (2 a E) (Johnson, "Contact
Mechanics", 1985, eq. 3.38). docs/physics.md, "Leaves on a support".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CompliantSupport:
    """A compliant support under the food: its top face's height above the plate frame P,
    its footprint (a rectangle centred on P's origin, half sizes along P's x and y), its
    Young's modulus and Poisson's ratio."""

    height_P_m: float
    half_size_m: tuple[float, float]
    modulus_pa: float
    poisson_ratio: float = 0.3  # an open, air-filled stack of leaves, foam-like

    def covers(self, xy_P: np.ndarray) -> bool:
        """Whether the point (x, y in the plate frame) lies over this support."""
        return abs(xy_P[0]) <= self.half_size_m[0] and abs(xy_P[1]) <= self.half_size_m[1]


@dataclass(frozen=True)
class Backing:
    """The supports a food may lie on, in the plate frame P. Anywhere no compliant support
    covers is rigid (the glazed plate, its rim, the table)."""

    R_WP: np.ndarray
    p_WP: np.ndarray
    compliant: tuple[CompliantSupport, ...] = ()

    def support_under(self, p_W: np.ndarray) -> CompliantSupport | None:
        """The highest compliant support under the world point p_W, or None (rigid)."""
        p_P = self.R_WP.T @ (np.asarray(p_W, dtype=float) - self.p_WP)
        covering = [s for s in self.compliant if s.covers(p_P[:2])]
        return max(covering, key=lambda s: s.height_P_m) if covering else None

    def indentation_m(self, p_W: np.ndarray, force_n: float, punch_radius_m: float) -> float:
        """How far the support under p_W yields beneath a flat punch of the given radius
        pressing with force_n (0 where it is rigid)."""
        support = self.support_under(p_W)
        if support is None:
            return 0.0
        nu = support.poisson_ratio
        return force_n * (1.0 - nu * nu) / (2.0 * punch_radius_m * support.modulus_pa)


def punch_radius_m(tip_area_m2: float) -> float:
    """Radius of the disc with a tine tip's loaded area."""
    return math.sqrt(tip_area_m2 / math.pi)
