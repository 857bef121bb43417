"""The success judgement of a trial: one object that watches the simulation step by step.

:class:`AcquisitionMonitor` is called after every plant step (and after the skewer's
update). It stops the run when the simulation diverges and, once the lift is over, checks
the issue's definition of success: the food's lowest point at least ``success_height_m``
above its support, moving with the fork (drift seen from the fork below
``with_fork_drift_m``) and held by at least one tine, from the end of the lift through the
whole hold. :func:`failure_reason` names a failure from the skewer's history, and from
whether the fork met the plate, its rim or the bed before any tine touched the food
(:meth:`AcquisitionMonitor.watch_fork`: ``blocked``, a fork stopped on its way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from manipulation.contacts import geometry_id_pairs

REASONS = (
    "success",
    "missed",
    "blocked",
    "pushed_away",
    "slipped_off",
    "tore_off",
    "planning_failed",
    "sim_diverged",
)


@dataclass(frozen=True)
class SuccessCriteria:
    """What counts as an acquisition (see ``ExecutionConfig``, which carries these)."""

    success_height_m: float = 0.03
    with_fork_drift_m: float = 0.01
    max_food_speed_m_s: float = 5.0


@dataclass(frozen=True)
class SettledFailure:
    """When the rest of a trial cannot change its outcome (:meth:`AcquisitionMonitor.
    failure_settled`): from the start of the lift on (the fork only rises, then holds still),
    no tine inside the food, the food resting on its support (its lowest point at most
    ``rest_height_m`` above it, every point of it slower than ``rest_speed_m_s``), and every
    tine tip at least ``clearance_m`` above the highest point the food could reach with its
    kinetic energy. Nothing can then touch the food again, so no tine can pierce it: the
    trial has failed, for the reason its history already gives."""

    rest_height_m: float = 0.002
    rest_speed_m_s: float = 0.005
    clearance_m: float = 0.01


class AcquisitionMonitor:
    """Watches one trial: divergence every step, the hold from ``lift_end`` (s) on."""

    def __init__(
        self,
        station,
        criteria: SuccessCriteria,
        lift_end: float,
        dt: float,
        lift_start: float | None = None,
        settled: SettledFailure = SettledFailure(),
    ):
        """``lift_start``: when the lift begins (None: never check :meth:`failure_settled`)."""
        self.criteria = criteria
        self.lift_end = lift_end
        self.lift_start = lift_start
        self.settled = settled
        self.dt = dt
        self._plant = station.plant
        self._food = station.food_body
        self._fork = station.plant.GetBodyByName("fork_mount")
        self._skewer = station.skewer
        self.support_z = station.support_height_m()
        self._points_O = station.food.surface_points()
        self._reach_m = float(np.max(np.linalg.norm(self._points_O, axis=1)))
        tines = station.skewer.geometry if station.skewer is not None else []
        self._tips_F = np.array([g.tip_F for g in tines]).reshape(-1, 3)
        self._p_FO_start = None
        self._fork_geometries = frozenset(station.plant.GetCollisionGeometriesForBody(self._fork))
        self._support_geometries = station.support_geometry_ids()
        self.fork_blocked = False  # the fork met the support before any tine touched the food
        self.held_since: float | None = None
        self.diverged = False
        # Where the food's translational velocity v_WO sits in the plant's state [q; v]:
        # the last three velocities of its floating joint (w_WO, v_WO), both in W.
        v0 = self._plant.num_positions() + self._food.floating_velocities_start_in_v() + 3
        self._v_WO = slice(v0, v0 + 3)

    def check_divergence(self, pc) -> bool:
        """Whether the state after this step is non-finite or the food flies off; a
        diverged run is never a success."""
        # Read from the state itself: evaluating the body's velocity would compute the
        # kinematics here (~50 us a step in all, against ~15 us).
        state = self._plant.GetPositionsAndVelocities(pc)
        vx, vy, vz = state[self._v_WO].tolist()
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        # A finite sum has finite terms; only a sum that is not finite needs the exact test.
        finite = math.isfinite(sum(state.tolist())) or bool(np.isfinite(state).all())
        if not (finite and speed <= self.criteria.max_food_speed_m_s):
            self.diverged = True
        return self.diverged

    def watch_fork(self, pc) -> None:
        """Until a tine first touches the food: note whether the fork touches the plate, its
        rim or the bed (``fork_blocked``). A fork that meets them first is stopped on its
        way, as the robot's was when its entry hit the rim: a failure the real data
        collection recorded, not the plan missing the food (``missed``)."""
        skewer = self._skewer
        if self.fork_blocked or skewer is None or skewer.any_touched():
            return
        pairs = geometry_id_pairs(self._plant.get_contact_results_output_port().Eval(pc))
        fork, support = self._fork_geometries, self._support_geometries
        self.fork_blocked = any(
            (a in fork and b in support) or (b in fork and a in support) for a, b in pairs
        )

    def observe(self, t: float, pc) -> None:
        """Judge the state at time ``t`` (after the skewer's update of this step)."""
        if t < self.lift_end - 1e-9:
            return
        X_WO = self._food.EvalPoseInWorld(pc)
        lowest = float(np.min(self._heights(X_WO)))
        p_FO = (self._fork.EvalPoseInWorld(pc).inverse() @ X_WO).translation()
        self._p_FO_start = p_FO if self._p_FO_start is None else self._p_FO_start
        with_fork = np.linalg.norm(p_FO - self._p_FO_start) < self.criteria.with_fork_drift_m
        high = lowest - self.support_z >= self.criteria.success_height_m
        skewer = self._skewer
        if high and with_fork and (skewer is None or skewer.num_inside() > 0):
            self.held_since = t if self.held_since is None else self.held_since
        else:
            self.held_since = None

    def _heights(self, X_WO) -> np.ndarray:
        """The world heights of the food's surface points at pose X_WO."""
        return X_WO.rotation().matrix()[2] @ self._points_O.T + X_WO.translation()[2]

    def failure_settled(self, t: float, pc) -> bool:
        """Whether the trial has failed for good at time ``t`` (:class:`SettledFailure`):
        the rest of it could change neither its label nor its reason."""
        skewer = self._skewer
        if self.lift_start is None or t < self.lift_start - 1e-9 or skewer is None:
            return False
        if skewer.num_inside() > 0:
            return False
        heights = self._heights(self._food.EvalPoseInWorld(pc))
        if float(np.min(heights)) - self.support_z > self.settled.rest_height_m:
            return False
        V_WO = self._food.EvalSpatialVelocityInWorld(pc)
        speed = float(np.linalg.norm(V_WO.translational()))
        speed += float(np.linalg.norm(V_WO.rotational())) * self._reach_m
        if speed > self.settled.rest_speed_m_s:
            return False
        X_WF = self._fork.EvalPoseInWorld(pc)
        lowest_tip = float(np.min(X_WF.rotation().matrix()[2] @ self._tips_F.T))
        lowest_tip += float(X_WF.translation()[2])
        reach = float(np.max(heights)) + speed * speed / (2 * 9.81)
        return lowest_tip - reach > self.settled.clearance_m

    @property
    def held_throughout(self) -> bool:
        """Held from the end of the lift (within a step) to now."""
        return self.held_since is not None and self.held_since - self.lift_end < 1.5 * self.dt

    def outcome(self) -> tuple[bool, str]:
        """(success, reason) of the trial so far."""
        if self.diverged:
            return False, "sim_diverged"
        if self.held_throughout:
            return True, "success"
        return False, failure_reason(self._skewer, self.fork_blocked)


def failure_reason(skewer, fork_blocked: bool = False) -> str:
    """Why the food was not acquired, from the skewer's history: never touched (blocked if
    the fork met the plate, its rim or the bed first, else missed), touched but never
    pierced (pushed_away), or pierced and lost: tore_off if any tine tore out, else
    slipped_off."""
    if skewer is None or not skewer.any_touched():
        return "blocked" if fork_blocked else "missed"
    if not skewer.any_punctured():
        return "pushed_away"
    reasons = [t.release_reason for t in skewer.tines if t.release_reason]
    return "tore_off" if "tore_off" in reasons else "slipped_off"
