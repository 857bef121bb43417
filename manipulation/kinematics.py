"""Small inverse-kinematics helpers on a built station's plant."""

from __future__ import annotations

import numpy as np

from manipulation.errors import BitesimError


def arm_position_indices(plant, arm) -> list[int]:
    """Indices of the arm model instance's positions in the plant's position vector."""
    indices = []
    for j in plant.GetJointIndices(arm):
        joint = plant.get_joint(j)
        start = joint.position_start()
        indices.extend(range(start, start + joint.num_positions()))
    return sorted(indices)


class IkSolveError(BitesimError):
    """No joint configuration reaches the requested tine-tip pose."""


def fork_down_rotation(yaw_rad: float = 0.0):
    """R_WT for the fork pointing straight down (tine axis along -z_W), rotated by yaw."""
    from pydrake.math import RotationMatrix

    return RotationMatrix.MakeZRotation(yaw_rad) @ RotationMatrix.MakeXRotation(np.pi)


def make_inverse_kinematics(plant, plant_context, with_joint_limits: bool = True):
    """Drake's InverseKinematics without the skewer couplings.

    InverseKinematics adds every distance constraint of the plant to its program, active
    or not; the skewer model's fork-food couplings (manipulation/skewer.py) are switched
    off outside a pierced trial and must not constrain the arm, so they are removed.
    """
    from pydrake.multibody.inverse_kinematics import InverseKinematics

    ik = InverseKinematics(plant, plant_context, with_joint_limits=with_joint_limits)
    prog = ik.get_mutable_prog()
    for binding in list(prog.GetAllConstraints()):
        if type(binding.evaluator()).__name__ == "PointToPointDistanceConstraint":
            prog.RemoveConstraint(binding)
    return ik


def solve_tine_tip_pose(station, p_WT, R_WT, q_seed, position_tol_m=1e-4, angle_tol_rad=1e-3):
    """Arm joint positions placing the tine tip T at p_WT with orientation R_WT (SNOPT).

    Seeded and regularised towards ``q_seed`` so that consecutive solves stay continuous.
    """
    from pydrake.solvers import Solve

    plant = station.plant
    # A context from the station has the skewer couplings switched off: IK adds the
    # plant's active constraints, and a coupling to the food would make it infeasible.
    # One per station, reset to the default state for each solve (a diagram context with
    # the camera's renderer costs ~20 ms to create).
    if "ik_context" not in station.handles:
        station.handles["ik_context"] = station.create_context(render=False)
    plant_context = plant.GetMyMutableContextFromRoot(station.handles["ik_context"])
    plant.SetDefaultState(plant_context, plant_context.get_mutable_state())
    ik = make_inverse_kinematics(plant, plant_context)
    tip = station.tine_tip_frame()
    p = np.asarray(p_WT, dtype=float)
    ik.AddPositionConstraint(
        tip, np.zeros(3), plant.world_frame(), p - position_tol_m, p + position_tol_m
    )
    ik.AddOrientationConstraint(plant.world_frame(), R_WT, tip, type(R_WT)(), angle_tol_rad)
    prog = ik.get_mutable_prog()
    arm = station.arm_instance
    q_full = plant.GetPositions(plant_context)
    # Non-arm positions (the free food body) are fixed at their defaults.
    index = arm_position_indices(plant, arm)
    others = [i for i in range(plant.num_positions()) if i not in index]
    q_vars = ik.q()
    if others:
        prog.AddBoundingBoxConstraint(q_full[others], q_full[others], q_vars[others])
    prog.AddQuadraticErrorCost(np.eye(len(index)), np.asarray(q_seed, dtype=float), q_vars[index])
    guess = q_full.copy()
    guess[index] = q_seed
    prog.SetInitialGuess(q_vars, guess)
    result = Solve(prog)
    if not result.is_success():
        raise IkSolveError(f"IK found no arm pose for tine tip at {np.round(p, 4).tolist()}")
    return result.GetSolution(q_vars)[index]


PREGRASP_HEIGHT_M = 0.12  # tine tip above the food's support surface: ADA's ~8.5 cm stroke + margin


def pregrasp_positions(station, p_WO=None, height_m: float = PREGRASP_HEIGHT_M, yaw_rad=0.0):
    """Arm positions with the fork pointing down, its tip ``height_m`` above the food.

    From here the wrist camera looks at the food (the observation pose). ``p_WO``
    defaults to the food's initial position.
    """
    p = np.array(station.X_WO_initial.translation() if p_WO is None else p_WO, dtype=float)
    target = np.array([p[0], p[1], p[2] - station.food.half_height_m() + height_m])
    return solve_tine_tip_pose(
        station, target, fork_down_rotation(yaw_rad), station.options.arm.ready_positions
    )
