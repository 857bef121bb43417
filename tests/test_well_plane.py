"""The food meets the plate's well as a half-space (manipulation/well_plane.py)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Box, ProximityProperties, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from manipulation import warm
from manipulation.contacts import contact_pairs
from manipulation.station import StationOptions
from manipulation.trial_setup import setup_trial, station_for
from manipulation.well_plane import PLANE_GEOMETRY, WELL_GEOMETRY, add_well_plane


def _ids(station):
    inspector = station.scene_graph.model_inspector()
    plane, well = station.handles["well_plane"]
    food = station.plant.GetCollisionGeometriesForBody(station.food_body)[0]
    robot = [
        g
        for g in inspector.GetAllGeometryIds()
        if inspector.GetProximityProperties(g) is not None
        and inspector.GetName(g).split("::")[0] in ("jaco", "fork")
    ]
    return inspector, plane, well, food, robot


@pytest.mark.parametrize("scene", ["isolated", "wall", "lettuce"])
def test_the_plane_is_the_well_top(scene):
    station = station_for(setup_trial(scene, "apple", 0), StationOptions(camera=None))
    inspector, plane, well, _, _ = _ids(station)
    assert inspector.GetName(plane).endswith(PLANE_GEOMETRY)
    X_WG = inspector.GetPoseInFrame(plane)  # anchored: its frame is the world's
    X_WP = station.handles["X_WP"]  # the plate frame's origin is the well's top centre
    assert np.allclose(X_WG.translation()[2], X_WP.translation()[2], atol=1e-12)
    assert np.allclose(X_WG.rotation().matrix()[:, 2], [0.0, 0.0, 1.0], atol=1e-12)


@pytest.mark.parametrize("foods", [("apple", "carrot", "grape"), ("cantaloupe", "banana")])
def test_only_the_food_meets_the_plane_and_only_the_plane(foods):
    """On a fresh build and on a kept station after each piece is loaded (a replaced
    proximity role loses its filters, so load_food applies them again)."""
    warm.clear()
    for seed, food in enumerate(foods):
        station = station_for(setup_trial("isolated", food, seed), StationOptions(camera=None))
        inspector, plane, well, food_id, robot = _ids(station)
        assert inspector.CollisionFiltered(food_id, well)
        assert not inspector.CollisionFiltered(food_id, plane)
        assert robot and all(inspector.CollisionFiltered(plane, g) for g in robot)
        tines = [g for g in robot if "tine" in inspector.GetName(g)]
        assert tines and not any(inspector.CollisionFiltered(well, g) for g in tines)
    warm.clear()


@pytest.mark.parametrize("food", ["apple", "cantaloupe", "grape"])
def test_a_resting_piece_presses_on_the_plane(food):
    """After 0.3 s at rest the food's only support contact is the plane, reported as the
    plate's well, and it carries the piece's weight (and a wet piece's juice film's pull)."""
    station = station_for(setup_trial("isolated", food, 0), StationOptions(camera=None))
    context = station.create_context(render=False)
    Simulator(station.diagram, context).AdvanceTo(0.3)
    pc = station.plant.GetMyContextFromRoot(context)
    pairs = contact_pairs(station.plant, station.scene_graph, pc)
    pairs = [p for p in pairs if "food" in (p.a + p.b)]
    assert {frozenset((p.a.split("::")[0], p.b.split("::")[0])) for p in pairs} == {
        frozenset(("food", "plate"))
    }
    assert {p.a if p.a.startswith("plate") else p.b for p in pairs} == {f"plate::{WELL_GEOMETRY}"}
    weight = station.food.mass_kg() * 9.81
    lift = sum(abs(p.force_W[2]) for p in pairs)
    if station.adhesion is None:
        assert lift == pytest.approx(weight, rel=0.1)
    else:
        assert lift > 0.9 * weight


def test_a_plate_without_a_well_keeps_its_geometry():
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.005))
    scene_graph = builder.AddSystem(SceneGraph())
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    body = plant.AddRigidBody("plate", SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.01))
    plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform())
    plant.RegisterCollisionGeometry(
        body, RigidTransform(), Box(0.2, 0.2, 0.01), "tray", ProximityProperties()
    )
    assert add_well_plane(plant, scene_graph, body.body_frame()) is None
