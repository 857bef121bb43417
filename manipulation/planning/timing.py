"""Time-optimal path parameterisation with the toppra package (TOPP-RA), rest to rest.

:func:`toppra_reference` times a joint path q(s) (a cubic spline over the knots of
:mod:`manipulation.planning.ik`) under joint velocity and acceleration limits with the
``seidel`` solver and ``DiscretizationType.Interpolation`` on N >= 200 grid intervals,
which keeps the limits between grid points (shared/docs/stack-notes.md, Planning). The
result, :class:`PathReference`, is the exact piecewise-constant-s'' profile TOPP-RA
computed: s(t), s'(t), s''(t) by closed form on each grid interval.

:func:`drake_toppra_duration` solves the same path and limits with Drake's independent
``pydrake.multibody.optimization.Toppra`` (a cross-check, used by the tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manipulation.assets import make_parser, models_dir
from manipulation.planning.errors import PlanningError


@dataclass
class PathReference:
    """TOPP-RA's profile: grid s_i, speeds sd_i, constant s'' per interval, knot times."""

    ss: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray  # one per interval
    times: np.ndarray  # time at each grid point

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> tuple[float, float, float]:
        """(s, s', s'') at time t (clamped to [0, duration])."""
        t = min(max(t, 0.0), self.duration)
        i = int(np.searchsorted(self.times, t, side="right") - 1)
        i = min(max(i, 0), len(self.sdd) - 1)
        tau = t - self.times[i]
        u = self.sdd[i]
        return (
            float(self.ss[i] + self.sd[i] * tau + 0.5 * u * tau * tau),
            float(self.sd[i] + u * tau),
            float(u),
        )


def make_path(s_knots: np.ndarray, q_knots: np.ndarray):
    """The geometric path: toppra's cubic spline through the knots (not-a-knot ends)."""
    import toppra

    return toppra.SplineInterpolator(np.asarray(s_knots, float), np.asarray(q_knots, float))


def toppra_reference(path, v_max, a_max, gridpoints: int = 200) -> PathReference:
    """Rest-to-rest TOPP-RA of ``path`` under |q'| <= v_max, |q''| <= a_max."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING") if hasattr(toppra, "setup_logging") else None
    v_max = np.asarray(v_max, float)
    a_max = np.asarray(a_max, float)
    vel = constraint.JointVelocityConstraint(np.column_stack([-v_max, v_max]))
    acc = constraint.JointAccelerationConstraint(
        np.column_stack([-a_max, a_max]),
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )
    s0, s1 = path.path_interval
    grid = np.linspace(s0, s1, gridpoints + 1)
    instance = algo.TOPPRA([vel, acc], path, gridpoints=grid, solver_wrapper="seidel")
    sdd, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or sdd is None or not np.all(np.isfinite(sd)):
        raise PlanningError(
            "toppra",
            "feasible parameterisation",
            "TOPP-RA found no rest-to-rest profile under the joint limits",
        )
    sd = np.maximum(np.asarray(sd, float), 0.0)  # s-dot on the grid (clean -0)
    ds = np.diff(grid)
    # Constant s'' per interval: consistent with the speeds at both ends.
    u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * ds)
    dt = 2 * ds / np.maximum(sd[1:] + sd[:-1], 1e-12)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    return PathReference(ss=grid, sd=sd, sdd=u, times=times)


def drake_path(s_knots, q_knots):
    """The same cubic as :func:`make_path`, as a Drake PiecewisePolynomial (Hermite form)."""
    from pydrake.trajectories import PiecewisePolynomial
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(np.asarray(s_knots, float), np.asarray(q_knots, float))
    s = np.asarray(s_knots, float)
    return PiecewisePolynomial.CubicHermite(s, spline(s).T, spline(s, 1).T)


_ARM_PLANT = []


def _arm_only_plant():
    """The JACO2 alone (base welded), for Drake's Toppra, which needs one position per row."""
    if not _ARM_PLANT:
        from pydrake.multibody.plant import MultibodyPlant

        plant = MultibodyPlant(0.0)
        make_parser(plant).AddModels(str(models_dir() / "jaco" / "j2n6s300.urdf"))
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base"))
        plant.Finalize()
        _ARM_PLANT.append(plant)
    return _ARM_PLANT[0]


def drake_toppra_duration(plant, s_knots, q_knots, v_max, a_max, gridpoints: int = 200) -> float:
    """Duration of Drake's own TOPP-RA on the same path, limits and grid (cross-check).

    ``plant`` is only used by Drake for torque/frame constraints, which are not added; a
    plant with as many positions as the path (the arm alone) is built if needed.
    """
    from pydrake.multibody.optimization import Toppra, ToppraDiscretization

    path = drake_path(s_knots, q_knots)
    if plant.num_positions() != path.rows():
        plant = _arm_only_plant()
    grid = np.linspace(path.start_time(), path.end_time(), gridpoints + 1)
    toppra = Toppra(path, plant, grid)
    v_max = np.asarray(v_max, float)
    a_max = np.asarray(a_max, float)
    toppra.AddJointVelocityLimit(-v_max, v_max)
    toppra.AddJointAccelerationLimit(-a_max, a_max, ToppraDiscretization.kInterpolation)
    result = toppra.SolvePathParameterization()
    if result is None:
        raise PlanningError("toppra", "drake cross-check", "Drake's Toppra found no solution")
    return float(result.end_time())
