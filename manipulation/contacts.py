"""Reading the plant's contact results: which geometry pairs touch, and with what force."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manipulation.well_plane import PLANE_GEOMETRY, WELL_GEOMETRY


@dataclass(frozen=True)
class ContactPair:
    """One contact between two geometries (names as ``model::geometry`` or body names)."""

    a: str
    b: str
    kind: str  # "hydroelastic" or "point"
    force_W: tuple[float, float, float]
    area_m2: float  # hydroelastic surface area; 0 for point contact


def _geometry_label(plant, inspector, geometry_id) -> str:
    name = inspector.GetName(geometry_id).split("::")[-1]
    if name == PLANE_GEOMETRY:  # the well's top as the food meets it (anchored in W)
        return f"plate::{WELL_GEOMETRY}"
    body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
    model = plant.GetModelInstanceName(body.model_instance())
    return f"{model}::{name}"


def geometry_id_pairs(results) -> list[tuple]:
    """The (id, id) geometry pairs of every contact in a plant's ContactResults, point
    contacts first: the cheap form of :func:`contact_pairs` for a per-step test."""
    pairs = []
    for i in range(results.num_point_pair_contacts()):
        pair = results.point_pair_contact_info(i).point_pair()
        pairs.append((pair.id_A, pair.id_B))
    for i in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(i).contact_surface()
        pairs.append((surface.id_M(), surface.id_N()))
    return pairs


def contact_pairs(plant, scene_graph, plant_context) -> list[ContactPair]:
    """All current contacts of the plant, as plain records."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    inspector = query.inspector()
    pairs = []
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        pairs.append(
            ContactPair(
                _geometry_label(plant, inspector, surface.id_M()),
                _geometry_label(plant, inspector, surface.id_N()),
                "hydroelastic",
                tuple(np.asarray(info.F_Ac_W().translational(), dtype=float)),
                float(surface.total_area()),
            )
        )
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pairs.append(
            ContactPair(
                _geometry_label(plant, inspector, info.point_pair().id_A),
                _geometry_label(plant, inspector, info.point_pair().id_B),
                "point",
                tuple(np.asarray(info.contact_force(), dtype=float)),
                0.0,
            )
        )
    return pairs


def touching(pairs: list[ContactPair], model_a: str, model_b: str, kind: str | None = None) -> bool:
    """Whether any geometry of model ``model_a`` touches one of ``model_b``."""

    def owner(label: str) -> str:
        return label.split("::")[0]

    return any(
        {owner(p.a), owner(p.b)} == {model_a, model_b} and (kind is None or p.kind == kind)
        for p in pairs
    )
