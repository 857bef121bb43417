"""The juice film (manipulation/adhesion.py): its wetted area from the food's pose, its pull,
and what it does to a soft, wet slice - a vertical or tilted-vertical fork slides out, an
edge lift peels it off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from scipy.spatial import ConvexHull

from manipulation.adhesion import SUPPORT_WET_FRACTION, AdhesionConfig, FaceSamples
from manipulation.execute import run_trial
from manipulation.foods import get_food, sample_food
from manipulation.scene_spec import load_scene, sample_food_pose
from manipulation.seeding import stream
from manipulation.station import StationOptions, build_station


def _piece(name: str, seed: int, **changes):
    return dataclasses.replace(sample_food(get_food(name), stream(seed, "food_params")), **changes)


def _resting_pull(scene: str, piece) -> np.ndarray:
    spec = load_scene(scene)
    X_PO = sample_food_pose(spec, piece, stream(0, "food_pose"))
    station = build_station(spec, piece, X_PO, StationOptions(camera=None))
    assert station.adhesion is not None
    context = station.create_context()
    simulator = Simulator(station.diagram, context)
    simulator.AdvanceTo(0.2)
    return station.adhesion.force_W(station.adhesion.GetMyContextFromRoot(context))


def test_film_pressure_is_laplace_pressure():
    assert AdhesionConfig().film_pressure_pa == pytest.approx(2 * 0.072 / 100e-6)


@pytest.mark.parametrize("scene", ["isolated", "lettuce"])
def test_a_resting_slice_is_pulled_down_by_its_wetted_face(scene):
    piece = _piece("banana", 0)
    radius, _ = piece.dims_m
    pull = _resting_pull(scene, piece)
    support = SUPPORT_WET_FRACTION["bed" if scene == "lettuce" else "plate"]
    expected = AdhesionConfig().film_pressure_pa * piece.wet_fraction * support * np.pi * radius**2
    assert pull[:2] == pytest.approx([0.0, 0.0], abs=1e-9)
    # The wetted face is the slice's flat face (a 20-sided prism: 98% of the circle's area).
    assert -pull[2] == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("food", ["banana", "cantaloupe", "carrot", "apple"])
def test_surface_samples_cover_the_convex_hull(food):
    points = _piece(food, 3).surface_points()
    face = FaceSamples.of_convex(points, AdhesionConfig().sample_spacing_m)
    hull = ConvexHull(points)
    assert face.total_area_m2 == pytest.approx(hull.area, rel=1e-9)
    assert np.allclose(np.linalg.norm(face.n_O, axis=1), 1.0)
    # Every sample lies on the hull, inside it, with its facet's outward normal.
    offsets = face.p_O @ hull.equations[:, :3].T + hull.equations[:, 3]
    assert np.all(offsets <= 1e-12)
    assert np.allclose(np.max(offsets, axis=1), 0.0, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.tuples(*[st.floats(0.004, 0.06)] * 3), st.floats(0.001, 0.01))
def test_surface_samples_of_a_box_add_up_to_its_area(size, spacing):
    a, b, c = size
    corners = np.array([[x, y, z] for x in (-a, a) for y in (-b, b) for z in (-c, c)]) / 2
    face = FaceSamples.of_convex(corners, spacing)
    assert face.total_area_m2 == pytest.approx(2 * (a * b + b * c + c * a), rel=1e-9)


def _film_on_plate(food: str, seed: int = 0):
    piece = _piece(food, seed)
    spec = load_scene("isolated")
    station = build_station(
        spec, piece, sample_food_pose(spec, piece, stream(seed, "food_pose")),
        StationOptions(camera=None),
    )  # fmt: skip
    return piece, station.adhesion, station.support_height_m()


def _wetted_area(piece, film, X_WO: RigidTransform) -> float:
    q = X_WO.rotation().ToQuaternion()
    index, fraction = film.wetted([q.w(), q.x(), q.y(), q.z()], X_WO.translation())
    return float(fraction @ film.face.area_m2[index]) / piece.wet_fraction


def test_the_film_reaches_across_its_thickness_plus_the_stretch_its_pull_gives():
    config = AdhesionConfig()
    piece, film, _ = _film_on_plate("banana")
    stretch = config.film_pressure_pa * piece.min_extent_m() / piece.hydroelastic_modulus_pa
    assert film.reach_m == pytest.approx(config.film_thickness_m + stretch)
    assert 0.05e-3 < stretch < 0.2e-3  # a soft slice (E ~ 0.2 MPa) follows the plate


def test_a_cube_tilted_about_an_edge_stays_wetted_along_a_strip_of_reach_over_angle():
    """Rest: the whole bottom face. Tilted by theta about a bottom edge: the strip within
    the reach, width reach / sin(theta). Lifted by more than the reach: nothing."""
    piece, film, z = _film_on_plate("cantaloupe")
    x, y, h = piece.dims_m
    reach = film.reach_m
    rest = RigidTransform([0.0, -0.4, z + h / 2])
    assert _wetted_area(piece, film, rest) == pytest.approx(x * y, rel=1e-9)
    lifted = RigidTransform([0.0, -0.4, z + h / 2 + 1.01 * reach])
    assert _wetted_area(piece, film, lifted) == 0.0
    for theta in (0.005, 0.01, 0.02):
        # Rotate about the bottom edge at x = -x/2 (the body's y axis through that edge).
        X_EO = RigidTransform([x / 2, 0.0, h / 2])
        X_WE = RigidTransform(RollPitchYaw(0.0, -theta, 0.0), [-x / 2, -0.4, z])
        strip = min(reach / np.sin(theta), x) * y
        spacing = AdhesionConfig().sample_spacing_m
        area = _wetted_area(piece, film, X_WE @ X_EO)
        assert area == pytest.approx(strip, abs=2 * spacing * y)


@pytest.mark.parametrize("food", ["grape", "cherry_tomato", "spinach", "broccoli"])
def test_dry_skins_florets_and_leaves_have_no_film(food):
    piece = _piece(food, 0)
    assert piece.wet_fraction == 0.0
    spec = load_scene("isolated")
    station = build_station(
        spec, piece, sample_food_pose(spec, piece, stream(0, "food_pose")),
        StationOptions(camera=None),
    )  # fmt: skip
    assert station.adhesion is None


def test_a_vertical_fork_slides_out_of_a_wet_soft_slice_but_not_a_dry_one():
    """Pulling the whole film off at once takes more than soft flesh holds on the tines."""
    wet = run_trial("isolated", "banana", "VS-0", 0)
    assert wet.reason == "slipped_off" and wet.tines_punctured > 0, wet.summary()
    dry = run_trial(
        "isolated", "banana", "VS-0", 0, food_instance=_piece("banana", 0, wet_fraction=0.0)
    )
    assert dry.success, dry.summary()


def test_a_tilted_vertical_fork_slides_out_of_the_wet_slice_too():
    """Tilted tines still pull the whole flat face off at once: the slice slides on the
    plate under them instead of tipping, and the tines slide out. (Lifting back up their
    slots, they grip on the slots' walls only, so even a dry slice is held just enough: in
    seeds 0-7 it is in 4, the wet one in none. Seed 3 is one of the four.)"""
    wet = run_trial("isolated", "banana", "TV-0", 3)
    assert wet.reason == "slipped_off" and wet.tines_punctured > 0, wet.summary()
    dry = run_trial(
        "isolated", "banana", "TV-0", 3, food_instance=_piece("banana", 3, wet_fraction=0.0)
    )
    assert dry.success, dry.summary()


# A seed of the shipped dataset (isolated/banana/TA-0, trial 9): of that cell's successes,
# the slice the film held hardest (1.18 N peak pull against ~0.14 N of weight).
TA_PEEL_SEED = 1672884130739431996


def test_an_angled_fork_can_peel_the_same_kind_of_slice_off():
    """TA enters off centre and lifts the slice by one edge: the film lets go as it tilts."""
    record = run_trial("isolated", "banana", "TA-0", TA_PEEL_SEED)
    assert record.success, record.summary()


# -- the film's last evaluation, kept while the piece moves less than its slack ------------


@pytest.mark.parametrize(
    "scene, food, action",
    [
        ("isolated", "cantaloupe", "TA-0"),
        ("wall", "banana", "VS-0"),
        ("lettuce", "carrot", "TV-90"),
        ("isolated", "apple", "VS-90"),
    ],
)
def test_the_kept_evaluation_gives_the_film_of_every_step_bit_for_bit(
    monkeypatch, scene, food, action
):
    """With the last evaluation kept (a piece that moved less than its slack) and without
    (every step evaluated), the film's force and centroid are the same at every step, and
    the trial's record is the same."""
    from manipulation import adhesion, warm
    from manipulation.dataset.store import strip_wall_clock

    holds_at = adhesion._Evaluation.holds_at
    update = adhesion.WetAdhesion._update
    values, kept, way = {}, {"kept": 0, "evaluated": 0}, ["kept"]

    def recording(self, context, discrete_state):
        update(self, context, discrete_state)
        x = np.array(discrete_state.get_vector(self._state).get_value())
        values.setdefault(way[0], []).append(x)

    def counted(self, q_wxyz, p_WO, radius_m):
        if way[0] == "every step":
            return False
        held = holds_at(self, q_wxyz, p_WO, radius_m)
        kept["kept" if held else "evaluated"] += 1
        return held

    # The station's system binds its update when it is built: build it with the wrapper.
    warm.clear()
    monkeypatch.setattr(adhesion._Evaluation, "holds_at", counted)
    monkeypatch.setattr(adhesion.WetAdhesion, "_update", recording)
    with_kept = run_trial(scene, food, action, 3)
    way[0] = "every step"
    every_step = run_trial(scene, food, action, 3)
    warm.clear()
    assert len(values["kept"]) == len(values["every step"]) > 100
    for k, (a, b) in enumerate(zip(values["kept"], values["every step"], strict=True)):
        assert np.array_equal(a, b), k
    assert strip_wall_clock(with_kept.as_dict()) == strip_wall_clock(every_step.as_dict())
    assert kept["kept"] > 100, kept  # (re-evaluations: 0 for the cube at rest, ~200 on the bed)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-np.pi, np.pi),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(1e-9, 0.5),
)
def test_the_slack_test_bounds_a_rotation_by_twice_the_sine_of_its_half_angle(
    yaw, ax, ay, az, angle
):
    """``holds_at``'s turn, 2 sin(angle / 2), is how far a rotation by ``angle`` moves a
    unit vector at most: a pose turned by it is inside a slack just above that bound
    times the radius, and outside one just below it."""
    from pydrake.common.eigen_geometry import AngleAxis

    from manipulation.adhesion import _Evaluation, _unit

    axis = np.array([ax, ay, az])
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    R0 = RollPitchYaw(0.1, -0.2, yaw).ToRotationMatrix()
    q0 = R0.ToQuaternion()
    q1 = (R0 @ RotationMatrix(AngleAxis(angle, axis))).ToQuaternion()
    wxyz = lambda q: [q.w(), q.x(), q.y(), q.z()]  # noqa: E731
    turn = 2 * np.sin(angle / 2)
    radius = 0.03

    def evaluation(slack_m, slack_cos):
        return _Evaluation(_unit(wxyz(q0)), np.zeros(3), slack_m, slack_cos, np.zeros(6))

    above, below = 1 + 1e-6, 1 - 1e-6
    assert evaluation(turn * radius * above, turn * above).holds_at(wxyz(q1), np.zeros(3), radius)
    assert not evaluation(turn * radius * below, 1.0).holds_at(wxyz(q1), np.zeros(3), radius)
    assert not evaluation(1.0, turn * below).holds_at(wxyz(q1), np.zeros(3), radius)
    # and a translation adds its length; the quaternion's sign does not matter
    q1_negated = [-c for c in wxyz(q1)]
    shifted = np.array([0.0, 0.0, 1e-4])
    assert evaluation((turn * radius + 1e-4) * above, turn * above).holds_at(
        q1_negated, shifted, radius
    )


def test_the_edge_distance_is_how_far_a_point_is_from_changing_covers():
    from manipulation.adhesion import FilmSupport

    disc = FilmSupport(0.0, 1.0, radius_m=0.1)
    rectangle = FilmSupport(0.0, 1.0, half_size_m=(0.05, 0.02))
    points = np.array([[0.0, 0.0], [0.09, 0.0], [0.0, -0.12], [0.03, 0.015], [0.06, 0.0]])
    assert disc.edge_distance(points) == pytest.approx(
        [0.1, 0.01, 0.02, 0.1 - np.hypot(0.03, 0.015), 0.04]
    )
    assert rectangle.edge_distance(points) == pytest.approx([0.02, 0.02, 0.05, 0.005, 0.01])
