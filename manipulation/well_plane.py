"""The plate's well, as the food meets it: a rigid half-space at the well's top face.

The well is a rigid cylinder (models/plate/plate.urdf). Drake computes a compliant food's
contact with a rigid *mesh* by clipping every food tetrahedron that crosses the surface
against the mesh's triangles; against a half-space it slices each crossing tetrahedron
once, in closed form. A piece at rest takes about half the step's time on the half-space,
and no tessellation of the cylinder comes close (coarser triangles barely help, finer ones
cost more: docs/benchmarks.md, "The well as a plane"). So the food meets a half-space at
the cylinder's top, anchored in the world, and the cylinder stays for everything else:

- the food touches the plane and not the cylinder;
- the plane touches nothing but the food (the arm, the fork, the rim and the bed keep the
  cylinder and their own geometry, so the planner's clearance queries, which Drake cannot
  answer for a box or a cylinder against a half-space, are unchanged);
- a planning context hides the plane altogether (:func:`hide_from_distance_queries`).

The surface is the same plane, so the contact is the same physics; what changes is how
Drake cuts the contact patch into polygons (each polygon is a contact point of the SAP
solve), so outcomes move by the numerical amount a re-meshing moves them. Beyond the well's
radius the plane goes on where the real plate's rim and the table would be; a piece only
gets there by being thrown off the plate, which fails the trial either way.
"""

from __future__ import annotations

import logging

from pydrake.geometry import (
    Box,
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
)
from pydrake.math import RigidTransform


class _NoDeformableWarning(logging.Filter):
    """Drake warns that a rigid half-space takes no part in deformable contact; Bitesim has
    no deformable bodies, so the warning says nothing about its scenes."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "half spaces are not currently supported for deformable" not in record.getMessage()


logging.getLogger("drake").addFilter(_NoDeformableWarning())

WELL_GEOMETRY = "well"  # the plate's collision geometry whose top face the food rests on
PLANE_GEOMETRY = "well_plane"


def _well_geometry(plant, scene_graph, body):
    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        if inspector.GetName(gid).split("::")[-1] == WELL_GEOMETRY:
            return gid
    return None


def _pose_in_world_before_finalize(plant, body):
    """X_WB of a body welded to the world through a chain of weld joints, read from the
    joints (a plant that is not finalized has no context); None if it is not so welded."""
    X_WB = RigidTransform()
    while body.index() != plant.world_body().index():
        joint = next(
            (
                plant.get_joint(j)
                for j in plant.GetJointIndices()
                if plant.get_joint(j).child_body().index() == body.index()
            ),
            None,
        )
        if joint is None or joint.type_name() != "weld":
            return None
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        X_WB = X_PF @ joint.X_FM() @ X_CM.inverse() @ X_WB
        body = joint.parent_body()
    return X_WB


def add_well_plane(plant, scene_graph, plate_frame):
    """Register the half-space at the top of the plate body's ``well`` geometry (before
    ``Finalize``), with the well's contact properties. Returns (plane id, well id), or None
    when the plate has no ``well`` cylinder or box, or is not welded to the world (a scene's
    own plate keeps its geometry).

    The plane is anchored (registered on the world body): SceneGraph keeps anchored
    geometry out of the broad phase's per-step update, where a half-space's unbounded box
    beside a food inflated by its hydroelastic margin crashed Drake 1.51 (a segfault in
    ``FinalizePoseUpdate``, seen with the plane on the plate body)."""
    body = plate_frame.body()
    well = _well_geometry(plant, scene_graph, body)
    X_WB = _pose_in_world_before_finalize(plant, body)
    if well is None or X_WB is None:
        return None
    inspector = scene_graph.model_inspector()
    shape = inspector.GetShape(well)
    if isinstance(shape, Cylinder):
        half_height = shape.length() / 2
    elif isinstance(shape, Box):
        half_height = shape.depth() / 2
    else:
        return None
    X_BWell = inspector.GetPoseInFrame(well)
    X_WG = X_WB @ X_BWell @ RigidTransform([0.0, 0.0, half_height])  # +z out of the top
    properties = ProximityProperties(inspector.GetProximityProperties(well))
    plane = plant.RegisterCollisionGeometry(
        plant.world_body(), X_WG, HalfSpace(), PLANE_GEOMETRY, properties
    )
    return plane, well


def filter_well_plane(scene_graph, plane_and_well, food_geometries) -> None:
    """After ``Finalize``: the food meets the plane instead of the well, and the plane meets
    nothing else."""
    if plane_and_well is None:
        return
    plane, _ = plane_and_well
    inspector = scene_graph.model_inspector()
    others = [
        g
        for g in inspector.GetAllGeometryIds()
        if g != plane
        and g not in food_geometries
        and inspector.GetProximityProperties(g) is not None
    ]
    declaration = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(plane), GeometrySet(others)
    )
    scene_graph.collision_filter_manager().Apply(declaration)
    exclude_food_from_well(scene_graph, plane_and_well, food_geometries)


def exclude_food_from_well(scene_graph, plane_and_well, food_geometries) -> None:
    """The food does not meet the well's cylinder (it meets the plane). A kept station calls
    this after each piece is loaded: replacing the food's proximity role drops the food's
    own collision filters, while the plane's filters against everything else stay."""
    if plane_and_well is None:
        return
    _, well = plane_and_well
    declaration = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(list(food_geometries)), GeometrySet(well)
    )
    scene_graph.collision_filter_manager().Apply(declaration)


def hide_from_distance_queries(scene_graph, sg_context, plane_and_well, food_geometries) -> None:
    """In ``sg_context`` (a planning context), filter the plane against the food too, so that
    signed-distance queries over all pairs never meet a half-space."""
    if plane_and_well is None:
        return
    plane, _ = plane_and_well
    declaration = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(plane), GeometrySet(list(food_geometries))
    )
    scene_graph.collision_filter_manager(sg_context).Apply(declaration)
