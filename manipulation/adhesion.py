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


class WetAdhesion(LeafSystem):
    """Latches the film's pull on the food from the last step's contact results."""

    def __init__(self, plant, food_body, food_geometry_id, supports: dict, food_fraction: float,
                 config: AdhesionConfig = AdhesionConfig()):  # fmt: skip
        """``supports``: support GeometryId -> (wet fraction, unit normal n_W out of it)."""
        super().__init__()
        self._body_index = food_body.index()
        self._food_id = food_geometry_id
        self._supports = {
            gid: (float(frac) * float(food_fraction), np.asarray(n_W, dtype=float))
            for gid, (frac, n_W) in supports.items()
            if frac * food_fraction > 0.0
        }
        self._pressure = config.film_pressure_pa
        self._contacts = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", plant.get_body_poses_output_port().Allocate()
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
        results = self._contacts.Eval(context)
        force = np.zeros(3)
        moment_point = np.zeros(3)
        weight = 0.0
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            ids = (surface.id_M(), surface.id_N())
            if self._food_id not in ids:
                continue
            other = ids[1] if ids[0] == self._food_id else ids[0]
            if other not in self._supports:
                continue
            fraction, n_W = self._supports[other]
            f = self._pressure * fraction * surface.total_area()
            force -= f * n_W
            moment_point += f * np.asarray(surface.centroid())
            weight += f
        p_BoBq_B = np.zeros(3)
        if weight > 0.0:
            X_WB = self._poses.Eval(context)[int(self._body_index)]
            p_BoBq_B = X_WB.inverse().multiply(moment_point / weight)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([force, p_BoBq_B])
        )

    def _output(self, context, output) -> None:
        x = context.get_discrete_state(self._state).get_value()
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = np.array(x[3:])
        applied.F_Bq_W = SpatialForce(np.zeros(3), np.array(x[:3]))
        output.set_value([applied])
