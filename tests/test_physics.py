"""Headless contact-physics tests: settling, holding pose, tine force, camera."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from manipulation.foods import food_names, get_food, nominal_food
from manipulation.rest import simulate_rest
from manipulation.scene_spec import load_scene, scene_names

FOODS = food_names()


@pytest.mark.parametrize("scene", ["isolated", "wall", "lettuce"])
@pytest.mark.parametrize("food", FOODS)
def test_food_settles_with_contact_and_arm_holds_pose(scene, food):
    report = simulate_rest(scene, food, seed=0, duration_s=1.5, window_s=0.5)
    assert report.settle_drift_mm < 1.0, report
    # Hydroelastic contact lets the compliant food overlap the rigid plate slightly (its
    # pressure field); it must not sink: the overlap stays a small fraction of a millimetre
    # to a millimetre, never a large part of its thickness.
    assert report.min_clearance_mm > -1.5, report
    assert report.food_touches_plate, report.contacts
    assert report.tip_error_mm < 1.0, report
    assert report.max_rise_mm < 0.5, report  # nothing lifts it: it must not jump


LEAVES = [f for f in FOODS if get_food(f).shape == "leaf"]


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
@pytest.mark.parametrize("scene", ["isolated", "wall"])
@pytest.mark.parametrize("food", LEAVES)
def test_a_light_leaf_released_on_the_plate_stays_on_it(food, scene, seed):
    """A 0.5 g slab of 20 cm^2 is the stiffest contact per unit mass in the catalogue;
    released exactly touching, SAP at 5 ms threw most of them off the plate."""
    report = simulate_rest(scene, food, seed=seed, duration_s=0.5, window_s=0.2)
    assert report.max_rise_mm < 0.5, report


def press_tines(station, depth_max_m=0.005, speed_m_s=0.01):
    """Lower the fork straight down onto the food's top at a slow constant speed.

    Returns (penetration_m, force_n) samples, one per step: penetration of the tine tip
    below the food's (current) top, and the vertical force the tines exert on the food.
    """
    from pydrake.trajectories import PiecewisePolynomial

    from manipulation.contacts import contact_pairs
    from manipulation.kinematics import fork_down_rotation, solve_tine_tip_pose

    plant = station.plant
    X_WO = station.X_WO_initial
    half = station.food.half_height_m()
    top0 = X_WO.translation()[2] + half
    heights = top0 + 0.002 - np.linspace(0.0, 0.002 + depth_max_m, 8)
    q_prev = np.array(station.options.arm.ready_positions)
    knots = []
    for z in heights:
        p_WT = np.array([X_WO.translation()[0], X_WO.translation()[1], z])
        q_prev = solve_tine_tip_pose(
            station, p_WT, fork_down_rotation(), q_prev, position_tol_m=1e-5
        )
        knots.append(q_prev)
    duration = (0.002 + depth_max_m) / speed_m_s
    times = np.linspace(0.0, duration, len(knots))
    traj = PiecewisePolynomial.FirstOrderHold(times, np.array(knots).T)
    station.arm.follow(traj)
    context = station.create_context()
    pc = plant.GetMyContextFromRoot(context)
    plant.SetPositions(pc, station.arm_instance, knots[0])
    simulator = Simulator(station.diagram, context)
    samples = []
    dt = station.scene.plant.time_step
    for k in range(1, int(duration / dt) + 1):
        simulator.AdvanceTo(k * dt)
        X = station.food_body.EvalPoseInWorld(pc)
        tip_z = station.tine_tip_frame().CalcPoseInWorld(pc).translation()[2]
        force = np.zeros(3)
        for c in contact_pairs(plant, station.scene_graph, pc):
            if {c.a.split("::")[0], c.b.split("::")[0]} == {"fork", "food"}:
                force += np.array(c.force_W)
        samples.append((X.translation()[2] + half - tip_z, abs(force[2])))
    return np.array(samples)


@pytest.mark.parametrize("food", ["carrot", "banana", "grape", "cantaloupe"])
def test_tine_force_grows_with_depth(food):
    from manipulation.scene_spec import sample_food_pose
    from manipulation.station import StationOptions, build_station

    scene = load_scene("isolated")
    piece = nominal_food(get_food(food))
    X_PO = sample_food_pose(scene, piece, np.random.default_rng(0))
    station = build_station(scene, piece, X_PO, StationOptions(camera=None))
    samples = press_tines(station)
    assert np.isfinite(samples).all()
    # Mean force in 1 mm penetration bins rises bin over bin, from zero before contact.
    bins = [
        samples[(samples[:, 0] > lo) & (samples[:, 0] <= lo + 0.001), 1].mean()
        for lo in (0.0, 0.001, 0.002, 0.003)
    ]
    assert samples[samples[:, 0] < -0.0005, 1].max() == 0.0  # no force before touching
    assert all(b > a for a, b in zip(bins, bins[1:], strict=False)), bins
    assert bins[-1] > 0.05  # newtons: a real push, not numerical noise


def _observe(station):
    """Render RGB-D with the arm at the pre-grasp pose above the food's initial position."""
    from manipulation.camera import render_rgbd
    from manipulation.kinematics import pregrasp_positions

    context = station.create_context()
    pc = station.plant.GetMyContextFromRoot(context)
    station.plant.SetPositions(pc, station.arm_instance, pregrasp_positions(station))
    rgb, depth = render_rgbd(station, context)
    X_WC = station.camera.body_pose_in_world_output_port().Eval(
        station.camera.GetMyContextFromRoot(context)
    )
    return rgb, depth, X_WC


@pytest.mark.parametrize("scene", scene_names())
def test_camera_sees_the_food_from_pregrasp(scene):
    from pydrake.math import RigidTransform

    from manipulation.scene_spec import sample_food_pose
    from manipulation.station import build_station

    spec = load_scene(scene)
    piece = nominal_food(get_food("strawberry"))
    X_PO = sample_food_pose(spec, piece, np.random.default_rng(3))
    with_food = build_station(spec, piece, X_PO)
    rgb, depth, X_WC = _observe(with_food)
    # The same scene and arm pose with the food moved far under the table: the empty plate.
    away = build_station(spec, piece, RigidTransform([0.5, 0.5, -0.3]))
    away.X_WO_initial = with_food.X_WO_initial  # same pre-grasp pose
    rgb0, depth0, _ = _observe(away)
    changed = np.any(rgb.astype(int) != rgb0.astype(int), axis=2)
    assert changed.sum() > 100  # the food covers a patch of pixels
    finite = changed & np.isfinite(depth) & np.isfinite(depth0)
    assert np.all(depth[finite] <= depth0[finite] + 1e-6)  # the food is nearer than the plate
    # It appears where it is: project the food's centre through the camera model.
    p_C = X_WC.inverse() @ with_food.X_WO_initial.translation()
    intrinsics = with_food.camera.default_color_render_camera().core().intrinsics()
    u = intrinsics.focal_x() * p_C[0] / p_C[2] + intrinsics.center_x()
    v = intrinsics.focal_y() * p_C[1] / p_C[2] + intrinsics.center_y()
    rows, cols = np.nonzero(changed)
    assert abs(cols.mean() - u) < 12 and abs(rows.mean() - v) < 12, (cols.mean(), rows.mean(), u, v)
