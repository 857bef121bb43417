"""Inverse kinematics along Cartesian strokes, and the collision check, on the station plant.

:class:`StrokeIk` holds one Drake ``InverseKinematics`` program (SNOPT) per fork
orientation and re-solves it for each knot by moving the position box, the regularising
cost's nominal and the initial guess to the previous solution: consecutive solves are
seeded from the last, so the joint path is continuous. A stroke is solved at a coarse
knot spacing; the cubic joint spline through the knots is then checked against the
Cartesian line at the midpoints (forward kinematics only) and refined by bisection where
it strays, so few SNOPT solves buy a dense, exact path.

:class:`CollisionChecker` asks the scene graph for signed distances between the arm/fork
geometries and the environment (plate, food, bed, table).
"""

from __future__ import annotations

import time

import numpy as np

from manipulation.kinematics import make_inverse_kinematics
from manipulation.planning.errors import PlanningError
from manipulation.well_plane import hide_from_distance_queries

ENVIRONMENT_MODELS = ("plate", "food", "bed", "table")
ROBOT_MODELS = ("jaco", "fork")


def arm_position_indices(plant, arm) -> list[int]:
    indices = []
    for j in plant.GetJointIndices(arm):
        joint = plant.get_joint(j)
        indices.extend(
            range(joint.position_start(), joint.position_start() + joint.num_positions())
        )
    return sorted(indices)


class StrokeIk:
    """Repeated IK solves for the tine tip at a fixed orientation R_WT."""

    def __init__(self, station, plant_context, R_WT, config):
        self.station = station
        self.plant = plant = station.plant
        self.context = plant_context
        self.config = config
        self.R_WT = R_WT
        self.tip = station.tine_tip_frame()
        self.index = arm_position_indices(plant, station.arm_instance)
        self.ik = ik = make_inverse_kinematics(plant, plant_context)
        q_full = plant.GetPositions(plant_context)
        self.q_full = q_full.copy()
        others = [i for i in range(plant.num_positions()) if i not in self.index]
        q = ik.q()
        prog = ik.get_mutable_prog()
        if others:  # the food body: fixed at its (estimated) pose
            prog.AddBoundingBoxConstraint(q_full[others], q_full[others], q[others])
        tol = config.ik_position_tol_m
        self.position = ik.AddPositionConstraint(
            self.tip, np.zeros(3), plant.world_frame(), -tol * np.ones(3), tol * np.ones(3)
        )
        ik.AddOrientationConstraint(
            plant.world_frame(), R_WT, self.tip, type(R_WT)(), config.ik_angle_tol_rad
        )
        n = len(self.index)
        self.cost = prog.AddQuadraticErrorCost(np.eye(n), np.zeros(n), q[self.index])
        self.prog = prog
        self.lower = plant.GetPositionLowerLimits()[self.index]
        self.upper = plant.GetPositionUpperLimits()[self.index]
        from pydrake.solvers import SnoptSolver

        self.solver = SnoptSolver()
        self.solves = 0
        self.solve_time_s = 0.0

    def solve_from(self, p_WT, p_prev, q_prev, depth: int = 0) -> np.ndarray:
        """:meth:`solve` seeded from a solution ``q_prev`` at ``p_prev``; when SNOPT fails
        from that seed, walk there in halves (each half seeded from the last)."""
        try:
            return self.solve(p_WT, q_prev)
        except PlanningError:
            if depth >= 3:
                raise
        mid = 0.5 * (np.asarray(p_WT, float) + np.asarray(p_prev, float))
        q_mid = self.solve_from(mid, p_prev, q_prev, depth + 1)
        return self.solve_from(p_WT, mid, q_mid, depth + 1)

    def solve(self, p_WT, q_seed) -> np.ndarray:
        """Arm joints placing T at ``p_WT`` (orientation R_WT), nearest ``q_seed``."""
        p = np.asarray(p_WT, dtype=float)
        tol = self.config.ik_position_tol_m
        self.position.evaluator().set_bounds(p - tol, p + tol)
        q_seed = np.asarray(q_seed, dtype=float)
        n = len(q_seed)
        self.cost.evaluator().UpdateCoefficients(2 * np.eye(n), -2 * q_seed, q_seed @ q_seed)
        guess = self.q_full.copy()
        guess[self.index] = q_seed
        t0 = time.perf_counter()
        result = self.solver.Solve(self.prog, guess)
        self.solve_time_s += time.perf_counter() - t0
        self.solves += 1
        if not result.is_success():
            raise PlanningError(
                "ik",
                "reach",
                f"no arm pose puts the tine tip at {np.round(p, 4).tolist()} with the "
                f"primitive's orientation within joint limits ({result.get_solution_result()})",
            )
        return result.GetSolution(self.ik.q())[self.index]

    # -- forward kinematics ----------------------------------------------------------------

    def tip_pose(self, q_arm):
        self.plant.SetPositions(self.context, self.station.arm_instance, q_arm)
        return self.tip.CalcPoseInWorld(self.context)

    def pose_error(self, q_arm, a, b) -> tuple[float, float]:
        """(distance of T from the segment a-b, angle of R_WT error) at ``q_arm``."""
        X = self.tip_pose(q_arm)
        return line_distance(X.translation(), a, b), rotation_angle(X.rotation(), self.R_WT)

    # -- strokes ---------------------------------------------------------------------------

    def solve_line(self, a, b, q_seed, q_first=None):
        """Knots (s, q) of a continuous joint path moving T along the segment a -> b.

        s is the arc length of T along the line (m). ``q_first``: a known solution at a.
        Returns (s_knots, q_knots) after midpoint refinement.
        """
        from scipy.interpolate import CubicSpline

        a = np.asarray(a, float)
        b = np.asarray(b, float)
        length = float(np.linalg.norm(b - a))
        n = max(2, int(np.ceil(length / self.config.ik_spacing_m)) + 1)
        s_knots = list(np.linspace(0.0, length, n))
        direction = (b - a) / length
        q_prev = np.asarray(q_seed, float) if q_first is None else np.asarray(q_first, float)
        q_knots = [q_prev if q_first is not None else self.solve(a, q_prev)]
        for s_prev, s in zip(s_knots[:-1], s_knots[1:], strict=True):
            q_knots.append(self.solve_from(a + s * direction, a + s_prev * direction, q_knots[-1]))
        for _ in range(3):  # large joint steps: subdivide (a fast wrist, or a branch flip)
            steps = np.abs(np.diff(np.array(q_knots), axis=0)).max(axis=1)
            big = [k for k in range(len(steps)) if steps[k] > self.config.max_joint_step_rad]
            if not big:
                break
            for k in reversed(big):
                s_mid = 0.5 * (s_knots[k] + s_knots[k + 1])
                q_mid = self.solve(a + s_mid * direction, q_knots[k])
                s_knots.insert(k + 1, s_mid)
                q_knots.insert(k + 1, q_mid)
        for _ in range(4):  # bisection refinement where the spline strays from the line
            self._check_steps(q_knots)
            spline = CubicSpline(s_knots, np.array(q_knots), bc_type="not-a-knot")
            bad = []
            for k in range(len(s_knots) - 1):
                s_mid = 0.5 * (s_knots[k] + s_knots[k + 1])
                dist, ang = self.pose_error(spline(s_mid), a, b)
                if dist > self.config.interp_tol_m or ang > self.config.interp_tol_rad:
                    bad.append(k)
            if not bad:
                return np.array(s_knots), np.array(q_knots)
            for k in reversed(bad):
                s_mid = 0.5 * (s_knots[k] + s_knots[k + 1])
                q_mid = self.solve(a + s_mid * direction, 0.5 * (q_knots[k] + q_knots[k + 1]))
                s_knots.insert(k + 1, s_mid)
                q_knots.insert(k + 1, q_mid)
        raise PlanningError(
            "ik", "path interpolation", "the joint path does not follow the Cartesian line"
        )

    def _check_steps(self, q_knots) -> None:
        steps = np.abs(np.diff(np.array(q_knots), axis=0)).max(axis=1)
        if steps.max() > self.config.max_joint_step_rad:
            raise PlanningError(
                "ik",
                "joint continuity",
                f"a joint jumps {steps.max():.2f} rad between neighbouring stroke poses "
                f"(> {self.config.max_joint_step_rad} rad): the arm would leave the line",
            )


def line_distance(p, a, b) -> float:
    """Distance of point p from the segment a-b."""
    p, a, b = (np.asarray(x, float) for x in (p, a, b))
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def rotation_angle(R1, R2) -> float:
    """Angle (rad) of the rotation between two RotationMatrix objects."""
    m = np.asarray((R1.inverse() @ R2).matrix())
    return float(np.arccos(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0)))


class CollisionChecker:
    """Signed distances from the arm and fork to the plate, food, bed and table."""

    def __init__(self, station, diagram_context):
        self.station = station
        self.sg = station.scene_graph
        self.plant = station.plant
        self.sg_context = self.sg.GetMyMutableContextFromRoot(diagram_context)
        # Drake has no signed distance from a box or cylinder to a half-space: the food's
        # plane (manipulation/well_plane.py) is hidden from this context's queries.
        hide_from_distance_queries(
            self.sg,
            self.sg_context,
            station.handles.get("well_plane"),
            self.plant.GetCollisionGeometriesForBody(station.food_body),
        )
        self.plant_context = self.plant.GetMyContextFromRoot(diagram_context)
        inspector = self.sg.model_inspector()
        self.names = {}
        self.robot = set()
        self.env = set()
        for gid in inspector.GetAllGeometryIds():
            if inspector.GetProximityProperties(gid) is None:
                continue
            name = inspector.GetName(gid)
            model = name.split("::")[0]
            self.names[gid] = name
            if model in ROBOT_MODELS:
                self.robot.add(gid)
            elif model in ENVIRONMENT_MODELS:
                self.env.add(gid)
        self.queries = 0

    def closest(self, q_arm, margin: float, skip=lambda robot, env: False):
        """The closest robot-environment pair nearer than ``margin``: (distance, a, b) or None."""
        self.plant.SetPositions(self.plant_context, self.station.arm_instance, q_arm)
        query = self.sg.get_query_output_port().Eval(self.sg_context)
        self.queries += 1
        worst = None
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(margin):
            a, b = pair.id_A, pair.id_B
            if a in self.env and b in self.robot:
                a, b = b, a
            if not (a in self.robot and b in self.env):
                continue
            ra, eb = self.names[a], self.names[b]
            if skip(ra, eb):
                continue
            if worst is None or pair.distance < worst[0]:
                worst = (float(pair.distance), ra, eb)
        return worst

    def require_clear(self, q_arm, margin: float, where: str, skip=lambda r, e: False) -> None:
        hit = self.closest(q_arm, margin, skip)
        if hit is not None:
            dist, a, b = hit
            raise PlanningError(
                "collision",
                f"clearance {a} - {b}",
                f"{dist * 1000:.1f} mm < {margin * 1000:.1f} mm {where}",
            )
