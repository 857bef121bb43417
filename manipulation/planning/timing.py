"""Time-optimal path parameterisation with the toppra package (TOPP-RA), rest to rest.

:func:`toppra_reference` times a joint path q(s) (a cubic spline over the knots of
:mod:`manipulation.planning.ik`) under joint velocity and acceleration limits with the
``seidel`` solver and ``DiscretizationType.Interpolation`` on N >= 200 grid intervals,
which keeps the limits between grid points (shared/docs/stack-notes.md, Planning). The
result, :class:`PathReference`, is the exact piecewise-constant-s'' profile TOPP-RA
computed: s(t), s'(t), s''(t) by closed form on each grid interval. The two passes of
TOPP-RA run here on toppra's seidel stage solver (:func:`_time_optimal_speeds`), with the
arithmetic of toppra's ``TOPPRA`` class and without its per-stage Python: the same floats,
~4x faster (docs/benchmarks.md, "Planning").

:func:`drake_toppra_duration` solves the same path and limits with Drake's independent
``pydrake.multibody.optimization.Toppra`` (a cross-check, used by the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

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


@lru_cache(maxsize=32)
def _joint_constraints(v_max: tuple, a_max: tuple) -> tuple:
    """toppra's joint velocity and acceleration constraints for these limits. They hold no
    path, so one pair serves every path with the same limits; building them costs more than
    the solve (toppra formats its limits into strings in the constructors)."""
    import toppra.constraint as constraint

    v, a = np.asarray(v_max, float), np.asarray(a_max, float)
    return (
        constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        constraint.JointAccelerationConstraint(
            np.column_stack([-a, a]),
            discretization_scheme=constraint.DiscretizationType.Interpolation,
        ),
    )


def _time_optimal_speeds(solver, n_stages: int) -> np.ndarray | None:
    """TOPP-RA rest to rest on a prepared seidel solver: s' on the grid, or None if the path
    has no rest-to-rest profile.

    The same two passes and the same arithmetic as ``toppra.algorithm.TOPPRA
    .compute_parameterization(0, 0)``, so the same floats (tests/test_planning.py compares
    them bit for bit): backwards, the controllable sets K_i of squared speeds x = s'^2 (two
    stage LPs each); forwards, the greatest controllable x_{i+1}, shrunk by toppra's
    margins, with toppra's retries when a stage LP is infeasible by round-off. Only the
    Python around the solver's calls is leaner (no per-stage array checks or logging)."""
    from toppra.constants import MAX_TRIES, SMALL, TINY

    # Plain Python floats and lists in the loops (the same IEEE doubles as numpy's scalars,
    # so the same floats): numpy's per-element indexing and scalar checks cost as much as the
    # stage LPs themselves (docs/benchmarks.md, "Planning").
    solver.setup_solver()
    solve = solver.solve_stagewise_optim
    nan, isnan = math.nan, math.isnan
    lower = [0.0] * (n_stages + 1)  # K_i = [lower_i, upper_i]; K_N = [0, 0]: at rest
    upper = [0.0] * (n_stages + 1)
    g_upper = np.zeros(solver.get_no_vars())
    g_upper[0], g_upper[1] = 1e-9, -1.0
    g_lower = -g_upper
    for i in range(n_stages - 1, -1, -1):
        x_min, x_max = lower[i + 1], upper[i + 1]
        x_upper = float(solve(i, None, g_upper, nan, nan, x_min, x_max)[1])
        x_lower = float(solve(i, None, g_lower, nan, nan, x_min, x_max)[1])
        if isnan(x_lower) or isnan(x_upper):
            return None  # not controllable
        lower[i], upper[i] = (0.0 if x_lower < 0 else x_lower), x_upper
    if SMALL < lower[0] or upper[0] + SMALL < 0.0:  # x_start = 0 must be controllable
        return None
    deltas = solver.get_deltas().tolist()
    xs = [0.0] * (n_stages + 1)
    g_forward = np.zeros(solver.get_no_vars())
    g_forward[1] = -1.0
    i, tries = 0, 0
    while i < n_stages:
        g_forward[0] = -2 * deltas[i]
        u = float(solve(i, None, g_forward, xs[i], xs[i], lower[i + 1], upper[i + 1])[0])
        if isnan(u):
            if tries >= MAX_TRIES:
                return None
            xs[i] = max(xs[i] - TINY, 0.999 * xs[i])  # toppra's retry: slightly slower
            tries += 1
            continue
        tries = 0
        x_next = xs[i] + 2 * deltas[i] * u
        x_next = max(x_next - TINY, 0.9999 * x_next)
        xs[i + 1] = min(upper[i + 1], max(lower[i + 1], x_next))
        i += 1
    solver.close_solver()
    return np.sqrt(np.array(xs))


def toppra_reference(path, v_max, a_max, gridpoints: int = 200) -> PathReference:
    """Rest-to-rest TOPP-RA of ``path`` under |q'| <= v_max, |q''| <= a_max."""
    from toppra.solverwrapper.cy_seidel_solverwrapper import seidelWrapper

    constraints = _joint_constraints(
        tuple(np.asarray(v_max, float).tolist()), tuple(np.asarray(a_max, float).tolist())
    )
    s0, s1 = path.path_interval
    grid = np.linspace(s0, s1, gridpoints + 1)
    solver = seidelWrapper(list(constraints), path, grid, solve_lp1d=True)
    speeds = _time_optimal_speeds(solver, gridpoints)
    if speeds is None or not np.all(np.isfinite(speeds)):
        raise PlanningError(
            "toppra",
            "feasible parameterisation",
            "TOPP-RA found no rest-to-rest profile under the joint limits",
        )
    sd = np.maximum(speeds, 0.0)  # s-dot on the grid (clean -0)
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
