"""Trial setup, written once: the piece and its pose from the seed, the station, the
perceived pose, the observation and the plan.

Every entry point that runs a trial or a part of one goes through here (``execute``'s
trials and observations, ``bitesim plan``/``smoke``/``online``/``sweep``/``dataset``, the
settling check in ``rest`` and the replays), so a trial seed means the same piece, pose and
perception noise everywhere. Random draws come from the seed's named streams
(:mod:`manipulation.seeding`): "food_params" for the piece, "food_pose" for its pose,
"perception" for the estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from manipulation import warm
from manipulation.camera import render_rgbd
from manipulation.errors import ConfigError
from manipulation.foods import FoodInstance, get_food, sample_food
from manipulation.kinematics import pregrasp_positions
from manipulation.planning import Plan, PlanningConfig, PlanningError, plan_or_failure
from manipulation.primitives import PerceptionNoise, estimate_food_pose, get_primitive
from manipulation.scene_spec import SceneSpec, load_scene, sample_food_pose
from manipulation.seeding import stream
from manipulation.station import CameraConfig, Station, StationOptions, build_station


def check_seed(seed) -> int:
    """A trial seed as an int; a bool, a negative or a non-integer is refused."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError("seed", seed, "a non-negative integer")
    return int(seed)


def sample_piece(food: str, seed: int) -> FoodInstance:
    """The piece of catalogue food ``food`` that trial ``seed`` uses."""
    return sample_food(get_food(food), stream(check_seed(seed), "food_params"))


@dataclass(frozen=True)
class TrialSetup:
    """What trial ``seed`` puts on the plate: the scene, the piece and its pose X_PO in the
    plate frame P."""

    scene: SceneSpec
    piece: FoodInstance
    X_PO: RigidTransform
    seed: int


def setup_trial(scene, food: str, seed: int, piece: FoodInstance | None = None) -> TrialSetup:
    """Trial ``seed``'s scene, piece and pose. ``scene``: a name, a file or a SceneSpec;
    ``piece`` replaces the sampled piece (to study a food with other parameters); the pose
    is still drawn from the seed's "food_pose" stream."""
    seed = check_seed(seed)
    spec = scene if isinstance(scene, SceneSpec) else load_scene(scene)
    piece = piece if piece is not None else sample_piece(food, seed)
    return TrialSetup(spec, piece, sample_food_pose(spec, piece, stream(seed, "food_pose")), seed)


def station_for(
    setup: TrialSetup,
    options: StationOptions | None = None,
    decorate=None,
    fresh: bool = False,
) -> Station:
    """The station with the setup's piece in place: a kept (warm) one of the same kind with
    the piece loaded (manipulation/warm.py), or a new build when ``fresh`` or when
    ``decorate(builder, plant, scene_graph)`` adds systems of its own (a replay's
    visualizers), which a kept diagram cannot take. ``options`` defaults to no camera."""
    options = StationOptions(camera=None) if options is None else options
    if decorate is not None or fresh:
        return build_station(setup.scene, setup.piece, setup.X_PO, options, decorate=decorate)
    return warm.station_for(setup.scene, setup.piece, setup.X_PO, options)


def perceived_pose(station: Station, seed: int, noise: PerceptionNoise | None = None):
    """The food pose the robot perceives in trial ``seed``: the true one with perception
    noise from the seed's "perception" stream."""
    noise = PerceptionNoise() if noise is None else noise
    return estimate_food_pose(station.X_WO_initial, noise, stream(check_seed(seed), "perception"))


def observe(station: Station) -> tuple[np.ndarray, np.ndarray]:
    """The wrist camera's (rgb, depth) at the observation pose above the food, before any
    contact (the station needs a camera), rendered on the station's kept render context
    (:meth:`Station.render_context`)."""
    context = station.render_context()
    pc = station.plant.GetMyMutableContextFromRoot(context)
    station.plant.SetPositions(pc, station.arm_instance, pregrasp_positions(station))
    return render_rgbd(station, context)


def prepare_stations(trials, camera=None, render: bool = True) -> int:
    """Build now, and render once, the kept camera station of every kind the ``trials``
    ((scene, food, seed) triples) will need: the stations ``execute.render_observation`` and
    ``execute.run_trial(..., camera=camera)`` then load each piece into. A loop over the
    trials then neither builds a station (~15 MB each, which Drake keeps) nor renders on one
    for the first time (the render engine's buffers: ~20 MB each, ~100 MB for the first).
    Trials and observations are the same bit for bit whichever piece a station was built
    with and whatever it rendered before (tests/test_warm.py, tests/test_online.py).
    ``render=False`` builds them without the render (a process that only runs trials on them
    needs no render buffers). Returns how many stations were built."""
    options = StationOptions(camera=camera or CameraConfig())
    built = 0
    first = {}
    for scene, food, seed in trials:
        first.setdefault((scene, food), seed)
    for (scene, food), seed in first.items():
        setup = setup_trial(scene, food, seed)
        if not warm.is_kept(setup.scene, setup.piece, options):
            station = station_for(setup, options)
            if render:
                observe(station)
            built += 1
    return built


@dataclass
class TrialPlan:
    """A trial's station, the estimated food pose, and the plan (or its failure)."""

    station: Station
    X_WO_est: RigidTransform
    plan: Plan | None
    error: PlanningError | None = None

    def record(self) -> dict:
        if self.error is not None:
            return self.error.as_record()
        return {"status": "planned", **self.plan.summary()}


def build_trial_station(scene, food: str, seed: int, fresh: bool = True) -> Station:
    """Trial ``seed``'s station for planning alone (no camera, no skewer coupling)."""
    setup = setup_trial(scene, food, seed)
    return station_for(setup, StationOptions(camera=None, skewer=None), fresh=fresh)


def plan_trial(
    scene,
    food: str,
    action: str,
    seed: int,
    noise: PerceptionNoise | None = None,
    primitive_file=None,
    config: PlanningConfig | None = None,
    station: Station | None = None,
) -> TrialPlan:
    """Plan ``action`` for trial ``seed`` from the perceived pose; planning failures are
    returned, not raised."""
    primitive = get_primitive(action, primitive_file)
    if station is None:
        station = build_trial_station(scene, food, seed)
    X_WO_est = perceived_pose(station, seed, noise)
    plan, error = plan_or_failure(station, primitive, X_WO_est, config)
    return TrialPlan(station, X_WO_est, plan, error)
