"""Capillary adhesion of a wet food face to the surface it rests on (docs/physics.md).

A freshly cut, juicy face lying on a glazed plate is held to it by the liquid film between
them. Pulling the piece straight off has to break the whole film at once; lifting it by
one edge (peeling) only has to open the film along a line, so it takes far less force.
Hydroelastic contact gives the first for free once the film pulls on the contact patch: a
piece tilted about one edge keeps only a sliver of patch, and the film's pull shrinks
with it.

Model: while the food's compliant geometry touches a support (the plate's well, the
lettuce bed), the film pulls the food towards the support with

    F = p_film * phi_food * phi_support * A,   p_film = 2 gamma / h

applied at the contact patch's centroid along the support's normal, with A the
hydroelastic contact patch area, gamma the surface tension of the juice, h the film
thickness, phi_food the food's wetted fraction (catalogue ``wet_fraction``) and
phi_support the support's (``SUPPORT_WET_FRACTION``). A discrete-state LeafSystem latches
the force from the contact results of the last plant step (one step of latency, which
keeps the contact results -> applied force path free of an algebraic loop) and feeds it
to the plant's applied-spatial-force input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ContactResults, ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


@dataclass(frozen=True)
class AdhesionConfig:
    """The film's physical constants (shared by every food)."""

    # Surface tension of fruit juice / water at room temperature, 0.05-0.072 N/m; water's.
    surface_tension_n_m: float = 0.072
    # Film thickness: a cut face is a layer of broken parenchyma cells, 50-200 um across,
    # so the juice film it leaves on a smooth plate is about one cell deep.
    film_thickness_m: float = 100e-6

    @property
    def film_pressure_pa(self) -> float:
        """Laplace pressure of the film with a fully wetting plate: 2 gamma / h."""
        return 2.0 * self.surface_tension_n_m / self.film_thickness_m


# Fraction of a contact patch that a support wets. Glazed ceramic is smooth and wettable
# (contact angle of water ~ 0-20 deg); a bed of crumpled lettuce touches an item only
# along its ridges, with air between them.
SUPPORT_WET_FRACTION = {"plate": 1.0, "bed": 0.2}


def _rotate_into_body(q_wxyz, v_W) -> tuple[float, float, float]:
    """R_WB^T v_W for the body orientation given as a (not necessarily unit) quaternion
    [w, x, y, z]: a world vector expressed in the body frame."""
    w, x, y, z = (float(c) for c in q_wxyz)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    a, b, c = v_W
    # Columns of R_WB dotted with v_W.
    return (
        (1 - 2 * (y * y + z * z)) * a + 2 * (x * y + w * z) * b + 2 * (x * z - w * y) * c,
        2 * (x * y - w * z) * a + (1 - 2 * (x * x + z * z)) * b + 2 * (y * z + w * x) * c,
        2 * (x * z + w * y) * a + 2 * (y * z - w * x) * b + (1 - 2 * (x * x + y * y)) * c,
    )


class WetAdhesion(LeafSystem):
    """Latches the film's pull on the food from the last step's contact results."""

    def __init__(self, plant, food_body, food_geometry_id, supports: dict, food_fraction: float,
                 config: AdhesionConfig = AdhesionConfig()):  # fmt: skip
        """``supports``: support GeometryId -> (wet fraction, unit normal n_W out of it)."""
        super().__init__()
        self._body_index = food_body.index()
        self._food_id = food_geometry_id
        self._supports = {
            gid: (float(frac) * float(food_fraction), tuple(float(c) for c in n_W))
            for gid, (frac, n_W) in supports.items()
            if frac * food_fraction > 0.0
        }
        self._pressure = config.film_pressure_pa
        self._contacts = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        # The food's own state [quaternion wxyz, p_WBo, velocities]: a 13-vector is far
        # cheaper to evaluate from Python than the pose list of every body.
        self._food_state = self.DeclareVectorInputPort(
            "food_state", plant.num_multibody_states(food_body.model_instance())
        )
        # State: force on the food in W (3), application point in the food's frame (3).
        self._state = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(plant.time_step(), 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._output,
            prerequisites_of_calc={self.xd_ticket()},
        )

    def force_W(self, context) -> np.ndarray:
        """The film's current pull on the food (world frame), N."""
        return np.array(context.get_discrete_state(self._state).get_value()[:3])

    def _update(self, context, discrete_state) -> None:
        # Scalar arithmetic: this runs every step, and numpy's per-call overhead on
        # 3-vectors would dominate it.
        results = self._contacts.Eval(context)
        fx = fy = fz = cx = cy = cz = weight = 0.0
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            id_M, id_N = surface.id_M(), surface.id_N()
            if id_M == self._food_id:
                support = self._supports.get(id_N)
            elif id_N == self._food_id:
                support = self._supports.get(id_M)
            else:
                continue
            if support is None:
                continue
            fraction, n_W = support
            f = self._pressure * fraction * surface.total_area()
            fx, fy, fz = fx - f * n_W[0], fy - f * n_W[1], fz - f * n_W[2]
            c = surface.centroid()
            cx, cy, cz = cx + f * c[0], cy + f * c[1], cz + f * c[2]
            weight += f
        p_BoBq_B = (0.0, 0.0, 0.0)
        if weight > 0.0:
            q = self._food_state.Eval(context)
            p_BoBq_B = _rotate_into_body(q[:4], (cx / weight - q[4], cy / weight - q[5],
                                                 cz / weight - q[6]))  # fmt: skip
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.array((fx, fy, fz, *p_BoBq_B))
        )

    def _output(self, context, output) -> None:
        x = context.get_discrete_state(self._state).get_value()
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = np.array(x[3:])
        applied.F_Bq_W = SpatialForce(np.zeros(3), np.array(x[:3]))
        output.set_value([applied])
