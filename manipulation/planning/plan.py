"""The planning pipeline for one primitive, and the :class:`Plan` a simulation follows.

``plan_primitive(station, primitive, X_WO_est)`` runs, for the fork yaws of the primitive
(:func:`manipulation.primitives.candidate_yaws`, the preferred one first):

1. geometry: the tine-tip stroke from the *estimated* food pose;
2. IK (SNOPT, :class:`~manipulation.planning.ik.StrokeIk`): the start pose, then dense
   knots along the entry stroke and the lift, each seeded from the last;
3. collision: signed distances at the ready pose, along the joint-space move to the start
   pose and at the start pose (every arm and fork geometry ``clearance_m`` from the plate,
   food, bed and table: nothing touches before the stroke begins), and along the strokes
   (no arm link touches anything, the fork's handle and head not the plate, bed or
   table; the tines may touch the food, and the rim or bed at the bottom of a stroke);
4. TOPP-RA (toppra, seidel, Interpolation, N >= 200) per phase at 85% of the limits;
5. Ruckig tracking on the path parameter, with the joint limits enforced
   (:mod:`manipulation.planning.smoothing`).

The phases are move (ready -> start), entry (start -> end of insertion), dwell (hold) and
lift; each starts and ends at rest. Any failure is a :class:`PlanningError` naming the
stage and constraint.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from manipulation.planning.config import PlanningConfig
from manipulation.planning.errors import PlanningError
from manipulation.planning.ik import CollisionChecker, StrokeIk, line_distance, rotation_angle
from manipulation.planning.smoothing import JerkProfile, joint_derivatives, smooth_path
from manipulation.planning.timing import PathReference, make_path, toppra_reference
from manipulation.primitives import (
    candidate_yaws,
    fallback_yaws,
    fork_rotation,
    major_axis_yaw,
    primitive_geometry,
)

PHASES = ("move", "entry", "dwell", "lift")


@dataclass
class Phase:
    """One rest-to-rest piece of the plan."""

    name: str
    t0: float
    duration: float
    q_hold: np.ndarray  # the phase's end configuration (the held one for a dwell)
    path: object = None  # toppra SplineInterpolator (Q(s)); None for a dwell
    profile: JerkProfile | None = None
    reference: PathReference | None = None
    line: tuple[np.ndarray, np.ndarray] | None = None  # Cartesian segment of T, if a stroke
    time_scale: float = 1.0
    peaks: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def spline(self):
        return None if self.path is None else self.path.cspl

    def toppra_duration(self) -> float:
        return self.reference.duration if self.reference is not None else self.duration


@dataclass
class Plan:
    """A planned primitive: joint q, q', q'', q''' at any time, and the planned tip trace.

    The arm follows it through :func:`manipulation.execute.setpoint_trajectory` (sampled at
    the plant's step). Before 0 and after ``duration`` the plan holds its first / last
    configuration at rest.
    """

    primitive: object
    geometry: object  # StrokeGeometry
    X_WO_est: object
    phases: list[Phase]
    limits: object  # ArmLimits actually used (after the speed scaling)
    stats: dict = field(default_factory=dict)
    move_tip: tuple[np.ndarray, np.ndarray] | None = None  # (times, points) of the move by FK

    @property
    def duration(self) -> float:
        last = self.phases[-1]
        return last.t0 + last.duration

    def phase(self, name: str) -> Phase:
        for p in self.phases:
            if p.name == name:
                return p
        raise KeyError(name)

    def sample(self, t):
        """(q, v, a, jerk) arrays of shape (len(t), 6) at the times ``t``."""
        t = np.atleast_1d(np.asarray(t, float))
        n = len(self.phases[0].q_hold)
        out = [np.zeros((len(t), n)) for _ in range(4)]
        q0 = self._start_q()
        out[0][:] = q0
        for ph in self.phases:
            mask = t >= ph.t0
            if not np.any(mask):
                continue
            if ph.profile is None:
                out[0][mask] = ph.q_hold
                for k in (1, 2, 3):
                    out[k][mask] = 0.0
                continue
            local = t[mask] - ph.t0
            s, sd, sdd, sddd = ph.profile.evaluate(local)
            after = local >= ph.profile.duration
            sd[after] = sdd[after] = sddd[after] = 0.0
            q, v, a, j = joint_derivatives(ph.spline, s, sd, sdd, sddd)
            for k, x in enumerate((q, v, a, j)):
                out[k][mask] = x
        return tuple(out)

    def _start_q(self) -> np.ndarray:
        first = self.phases[0]
        if first.spline is None:
            return first.q_hold
        return np.asarray(first.spline(first.path.path_interval[0]), float)

    def tip_trace(self, t):
        """The planned tine-tip positions (W) at times t: the strokes' lines exactly."""
        t = np.atleast_1d(np.asarray(t, float))
        pts = np.zeros((len(t), 3))
        for ph in self.phases:
            mask = t >= ph.t0
            if not np.any(mask):
                continue
            if ph.line is not None:
                a, b = ph.line
                s, _, _, _ = ph.profile.evaluate(t[mask] - ph.t0)
                pts[mask] = a + np.outer(s, (b - a) / np.linalg.norm(b - a))
            elif ph.name == "dwell":
                pts[mask] = self.geometry.p_end
            elif self.move_tip is not None:
                ts, ps = self.move_tip
                local = t[mask] - ph.t0
                pts[mask] = np.column_stack([np.interp(local, ts, ps[:, k]) for k in range(3)])
        return pts

    def summary(self) -> dict:
        """Plain-data summary (the JSON of ``bitesim plan``)."""
        peaks = np.max([p.peaks for p in self.phases], axis=0)
        s = {
            "action": self.primitive.name,
            "duration_s": round(self.duration, 4),
            "phases": {
                p.name: {
                    "duration_s": round(p.duration, 4),
                    "toppra_duration_s": round(p.toppra_duration(), 4),
                    "time_scale": round(p.time_scale, 4),
                }
                for p in self.phases
            },
            "peak_fraction": {
                "velocity": round(float(peaks[0]), 4),
                "acceleration": round(float(peaks[1]), 4),
                "jerk": round(float(peaks[2]), 4),
            },
            "yaw_deg": round(math.degrees(self.geometry.yaw_rad), 2),
            "insertion_depth_m": round(self.geometry.depth_m, 4),
        }
        s.update({k: v for k, v in self.stats.items() if k not in s})
        return s


def _at(station, pc, q):
    station.plant.SetPositions(pc, station.arm_instance, q)
    return pc


def support_surface_z(station) -> float:
    """Height (W) of the surface the food rests on (the planner knows the static scene;
    only the food's pose is estimated)."""
    return station.support_height_m()


def _reach_model(station, context):
    """(shoulder point, hand length, wrist-shoulder distance) of the arm at its ready pose.

    The hand length is the distance from the tine tip back to the wrist (the origin of the
    last wrist body) along the fork.
    """
    plant = station.plant
    pc = plant.GetMyContextFromRoot(context)
    plant.SetPositions(pc, station.arm_instance, station.options.arm.ready_positions)
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(station.arm_instance)]
    shoulder = plant.GetBodyByName("arm", station.arm_instance).EvalPoseInWorld(pc)
    wrist = [b for b in bodies if b.name().startswith("wrist")][-1].EvalPoseInWorld(pc)
    tip = station.tine_tip_frame().CalcPoseInWorld(pc).translation()
    hand = float(np.linalg.norm(tip - wrist.translation()))
    ready = float(np.linalg.norm(wrist.translation() - shoulder.translation()))
    return shoulder.translation().copy(), hand, ready


def _reach_score(reach, primitive, X_WO_est, yaw) -> float:
    """How far the wrist would be from its ready-pose distance to the shoulder at the
    bottom of the stroke (lower is better): a tilted fork whose tines point away from the
    arm folds the elbow against its limit near the base, one pointing towards the arm
    stretches it at the plate's far rim (measured over the bench sweep: ordering the two
    yaws by this halves the plans that need the second one)."""
    shoulder, hand, ready = reach
    z_T = np.asarray(fork_rotation(yaw, primitive.pitch_rad).matrix())[:, 2]
    wrist = np.asarray(X_WO_est.translation()) - hand * z_T
    return abs(float(np.linalg.norm(wrist - shoulder)) - ready)


def _yaw_of(R) -> float:
    m = np.asarray(R.matrix())
    return math.atan2(m[1, 0], m[0, 0])


def planning_station(station):
    """The station to plan on: the trial's own.

    The skewer model's tine-food couplings are distance constraints, which Drake's
    InverseKinematics would impose even while inactive; StrokeIk builds its programs with
    :func:`manipulation.kinematics.make_inverse_kinematics`, which leaves them out, so no
    copy of the station is needed.
    """
    return station


def plan_primitive(
    station, primitive, X_WO_est, q_init=None, config: PlanningConfig | None = None
) -> Plan:
    """Plan ``primitive`` on the station's food at the estimated pose ``X_WO_est``."""
    t_begin = time.perf_counter()
    config = PlanningConfig() if config is None else config
    station = planning_station(station)
    plant = station.plant
    cache = station.handles.setdefault("planning_cache", {})
    if "context" not in cache:  # one planning context and checker per station, reused
        cache["context"] = station.create_context(render=False)
        cache["checker"] = CollisionChecker(station, cache["context"])
        cache["support_z"] = support_surface_z(station)
        cache["reach"] = _reach_model(station, cache["context"])
    context, checker = cache["context"], cache["checker"]
    pc = plant.GetMyContextFromRoot(context)
    plant.SetFreeBodyPose(pc, station.food_body, X_WO_est)
    q_init = np.array(station.options.arm.ready_positions if q_init is None else q_init, float)
    plant.SetPositions(pc, station.arm_instance, q_init)
    yaw_ref = _yaw_of(station.tine_tip_frame().CalcPoseInWorld(pc).rotation())
    checker.queries = 0
    checker.require_clear(q_init, config.clearance_m, "at the initial pose")
    pair = candidate_yaws(primitive, station.food, major_axis_yaw(X_WO_est.rotation()), yaw_ref)
    pair = sorted(pair, key=lambda y: _reach_score(cache["reach"], primitive, X_WO_est, y))
    yaws = tuple(pair) + fallback_yaws(primitive, station.food, yaw_ref)
    # Each yaw is tried from the initial pose as the IK seed, then (if the last joint has
    # to turn) from the initial pose with the last joint turned by the yaw change: a
    # different IK branch for the whole stroke.
    attempts = []
    for yaw in yaws:
        attempts.append((yaw, 0.0))
        turn = (yaw - yaw_ref + math.pi) % (2 * math.pi) - math.pi
        if abs(turn) > 1e-3:
            attempts.append((yaw, turn))
    failures = []
    for attempt, (yaw, turn) in enumerate(attempts):
        try:
            plan = _plan_with_yaw(
                station,
                pc,
                checker,
                primitive,
                X_WO_est,
                q_init,
                yaw,
                config,
                cache["support_z"],
                turn,
            )
        except PlanningError as err:
            failures.append(err)
            continue
        plan.stats["plan_time_s"] = round(time.perf_counter() - t_begin, 5)
        plan.stats["yaw_attempts"] = attempt + 1
        return plan
    first = failures[0]
    raise PlanningError(
        first.stage,
        first.constraint,
        f"{first.detail}; the other {len(failures) - 1} yaw/seed attempt(s) failed too, the last: "
        f"{failures[-1]}",
    )


def _plan_with_yaw(
    station, pc, checker, prim, X_WO_est, q_init, yaw, config, support_z, dyaw=0.0
) -> Plan:
    timings = {"ik_s": 0.0, "collision_s": 0.0, "toppra_s": 0.0, "ruckig_s": 0.0}
    geom = primitive_geometry(
        prim, station.food, X_WO_est, yaw, config.plate_clearance_m, support_z
    )
    t0 = time.perf_counter()
    ik = StrokeIk(station, pc, geom.R_WT, config)
    p_init = station.tine_tip_frame().CalcPoseInWorld(_at(station, pc, q_init)).translation()
    # Seed for the start pose: the initial pose, or (second try, see plan_primitive) the
    # initial pose with the last joint (whose axis is the fork's) turned by the yaw change.
    seed = np.array(q_init, float)
    seed[-1] += dyaw
    q_start = ik.solve_from(geom.p_start, p_init, seed)
    t1 = time.perf_counter()
    timings["ik_s"] += t1 - t0

    # Nothing may touch the plate, food, bed or table before the stroke begins.
    n_move = max(2, int(np.ceil(np.abs(q_start - q_init).max() / config.move_check_step_rad)) + 1)
    for u in np.linspace(0.0, 1.0, n_move)[1:]:
        checker.require_clear(
            q_init + u * (q_start - q_init), config.clearance_m, "on the way to the start pose"
        )
    t2 = time.perf_counter()
    timings["collision_s"] += t2 - t1

    s_entry, q_entry = ik.solve_line(geom.p_start, geom.p_end, q_start, q_first=q_start)
    s_lift, q_lift = ik.solve_line(geom.p_end, geom.p_lift, q_entry[-1], q_first=q_entry[-1])
    t3 = time.perf_counter()
    timings["ik_s"] += t3 - t2

    def stroke_skip(robot: str, env: str) -> bool:
        # During the strokes the tines are meant to touch the food, and may meet the rim
        # or the bed (contact the simulation resolves); the fork's other parts may touch
        # the food (a tall piece). Arm links must touch nothing, the fork's handle and
        # head not the plate, bed or table.
        if robot.startswith("fork::tine"):
            return True
        return robot.startswith("fork::") and env.startswith("food::")

    for name, qs in (("entry", q_entry), ("lift", q_lift)):
        for q in qs:
            checker.require_clear(q, 0.0, f"during the {name} stroke", stroke_skip)
    t4 = time.perf_counter()
    timings["collision_s"] += t4 - t3

    limits = config.limits.scaled(prim.speed_scaling)
    frac = config.toppra_fraction
    v = np.array(limits.velocity)
    a = np.array(limits.acceleration)
    j = np.array(limits.jerk)
    pieces = [
        ("move", make_path([0.0, float(np.linalg.norm(q_start - q_init))], [q_init, q_start]), None)
        if np.linalg.norm(q_start - q_init) > 1e-6
        else None,
        ("entry", make_path(s_entry, q_entry), (geom.p_start, geom.p_end)),
        ("dwell", None, None),
        ("lift", make_path(s_lift, q_lift), (geom.p_end, geom.p_lift)),
    ]
    phases = []
    t_now = 0.0
    for piece in pieces:
        if piece is None:
            continue
        name, path, line = piece
        if path is None:
            phases.append(Phase(name, t_now, prim.dwell_s, q_entry[-1].copy()))
            t_now += prim.dwell_s
            continue
        ta = time.perf_counter()
        ref = toppra_reference(path, frac * v, frac * a, config.toppra_gridpoints)
        tb = time.perf_counter()
        profile, peaks, lam = smooth_path(path.cspl, ref, (v, a, j), frac, config.segment_s)
        tc = time.perf_counter()
        timings["toppra_s"] += tb - ta
        timings["ruckig_s"] += tc - tb
        end_q = np.asarray(path.cspl(path.path_interval[1]), float)
        phases.append(
            Phase(name, t_now, profile.duration, end_q, path, profile, ref, line, lam, peaks)
        )
        t_now += profile.duration

    move_tip = None
    if phases[0].name == "move":
        ts = np.linspace(0.0, phases[0].duration, 16)
        qs, _, _, _ = Plan(prim, geom, X_WO_est, phases, limits).sample(ts)
        move_tip = (ts, np.array([ik.tip_pose(q).translation() for q in qs]))
    stats = {
        "timing_s": {k: round(v, 5) for k, v in timings.items()},
        "ik_solves": ik.solves,
        "ik_solve_time_s": round(ik.solve_time_s, 5),
        "ik_knots": {"entry": len(s_entry), "lift": len(s_lift)},
        "collision_queries": checker.queries,
    }
    return Plan(prim, geom, X_WO_est, phases, limits, stats, move_tip)


def stroke_deviation(plan: Plan, station, rate_hz: float = 1000.0, phases=("entry", "lift")):
    """Largest distance (m) of the tine tip from each stroke's line and orientation error
    (rad) from the primitive's, by forward kinematics of the commanded q at ``rate_hz``."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    tip = station.tine_tip_frame()
    worst_d, worst_a = 0.0, 0.0
    for ph in plan.phases:
        if ph.name not in phases or ph.line is None:
            continue
        ts = ph.t0 + np.arange(0.0, ph.duration + 1e-12, 1.0 / rate_hz)
        qs, _, _, _ = plan.sample(ts)
        a, b = ph.line
        for q in qs:
            plant.SetPositions(context, station.arm_instance, q)
            X = tip.CalcPoseInWorld(context)
            worst_d = max(worst_d, line_distance(X.translation(), a, b))
            worst_a = max(worst_a, rotation_angle(X.rotation(), plan.geometry.R_WT))
    return worst_d, worst_a
