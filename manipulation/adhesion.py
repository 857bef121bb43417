"""Capillary adhesion of a wet food face to the surface it rests on (docs/physics.md).

A freshly cut, juicy face lying on a glazed plate is held to it by the liquid film between
them. Pulling the piece straight off has to break the whole film at once; lifting it by
one edge (peeling) only has to open the film along a line, so it takes far less force.

Model: the film wets the part of the food's surface that faces a support (the plate's
well, the lettuce bed) and lies within the film's reach of it, and pulls the food towards
the support with

    F = p_film * phi_food * phi_support * A_wet,   p_film = 2 gamma / h

applied at the wetted area's centroid along the support's normal (gamma: surface tension
of the juice, h: film thickness, phi_food: the catalogue's ``wet_fraction``, phi_support:
``SUPPORT_WET_FRACTION``). The reach is the film's thickness plus the stretch the film's own
pull gives the piece, p_film * H / E (H the piece's height, E its modulus): a soft slice
follows the plate where a rigid body would lift off it. The wetted area is a geometric
quantity of the food's pose, sampled over its convex surface (:class:`FaceSamples`): it
does not depend on how far Drake's hydroelastic contact lets the piece sink into the plate
(micrometres), so a piece tilted by a fraction of a degree stays wetted, and one lifted by
an edge is released progressively, as a peeled film is. A discrete-state LeafSystem latches
the force from the food's pose at the start of each step and feeds it to the plant's
applied-spatial-force input. It keeps its last evaluation with the distance every test in
it (facing, reach, footprint) is from its threshold; while the piece has moved less than
that (a resting piece, most steps), the same samples are wetted and the kept value is
the film's, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


@dataclass(frozen=True)
class AdhesionConfig:
    """The film's physical constants (shared by every food)."""

    # Surface tension of fruit juice / water at room temperature, 0.05-0.072 N/m; water's.
    surface_tension_n_m: float = 0.072
    # Film thickness: a cut face is a layer of broken parenchyma cells, 50-200 um across,
    # so the juice film it leaves on a smooth plate is about one cell deep.
    film_thickness_m: float = 100e-6
    # Spacing of the points that sample the food's surface for the wetted area.
    sample_spacing_m: float = 0.002
    # A surface element faces the support when its outward normal is within 60 degrees of
    # the support's inward normal (flat faces rest at 0 degrees; the test only excludes
    # the sides and top of a piece).
    facing_cos: float = 0.5

    @property
    def film_pressure_pa(self) -> float:
        """Laplace pressure of the film with a fully wetting plate: 2 gamma / h."""
        return 2.0 * self.surface_tension_n_m / self.film_thickness_m

    def reach_m(self, height_m: float, modulus_pa: float) -> float:
        """How far from the support a face stays wetted: the film's thickness plus the
        stretch p_film * H / E that the film's pull gives a piece of height H."""
        return self.film_thickness_m + self.film_pressure_pa * height_m / modulus_pa


# Fraction of a wetted face that a support wets. Glazed ceramic is smooth and wettable
# (contact angle of water ~ 0-20 deg); a bed of crumpled lettuce touches an item only
# along its ridges, with air between them.
SUPPORT_WET_FRACTION = {"plate": 1.0, "bed": 0.2}


@dataclass(frozen=True)
class FaceSamples:
    """Points sampling a convex body's surface (body frame): position, the facet each lies
    on, and the area each stands for; with the facets' outward normals."""

    p_O: np.ndarray  # N x 3
    facet: np.ndarray  # N, index into facet_normals_O
    area_m2: np.ndarray  # N
    facet_normals_O: np.ndarray  # F x 3, unit, outward

    @classmethod
    def of_convex(cls, points_O: np.ndarray, spacing_m: float) -> FaceSamples:
        """Sample the convex hull of ``points_O`` about every ``spacing_m``: on each hull
        triangle, the centres of a grid along its two shorter edges that fall inside it,
        sharing the triangle's area equally (slivers get few samples, not n^2)."""
        from scipy.spatial import ConvexHull

        hull = ConvexHull(points_O)
        ps, facets, areas = [], [], []
        for k, simplex in enumerate(hull.simplices):
            corners = points_O[simplex]
            # Start at the corner opposite the longest edge: u, v are the shorter edges.
            edges = [np.linalg.norm(corners[(i + 2) % 3] - corners[(i + 1) % 3]) for i in range(3)]
            i = int(np.argmax(edges))
            a = corners[i]
            u, v = corners[(i + 1) % 3] - a, corners[(i + 2) % 3] - a
            n_u = max(1, math.ceil(np.linalg.norm(u) / spacing_m))
            n_v = max(1, math.ceil(np.linalg.norm(v) / spacing_m))
            s, t = np.meshgrid((np.arange(n_u) + 0.5) / n_u, (np.arange(n_v) + 0.5) / n_v)
            inside = (s + t <= 1.0).ravel()
            if not inside.any():  # a tiny triangle: its centroid
                st_in = np.array([[1 / 3, 1 / 3]])
            else:
                st_in = np.column_stack([s.ravel()[inside], t.ravel()[inside]])
            ps.append(a + st_in[:, :1] * u + st_in[:, 1:] * v)
            area = 0.5 * np.linalg.norm(np.cross(u, v))
            facets.append(np.full(len(st_in), k))
            areas.append(np.full(len(st_in), area / len(st_in)))
        return cls(
            np.vstack(ps), np.concatenate(facets), np.concatenate(areas), hull.equations[:, :3]
        )

    @property
    def n_O(self) -> np.ndarray:
        """Each sample's outward normal (N x 3)."""
        return self.facet_normals_O[self.facet]

    @property
    def total_area_m2(self) -> float:
        return float(self.area_m2.sum())


@dataclass(frozen=True)
class FilmSupport:
    """A flat support the film can wet: its height above the plate frame P, its wet
    fraction, and its footprint in P's x-y plane (a disc of ``radius_m`` or, if
    ``half_size_m`` is given, a centred rectangle)."""

    height_P_m: float
    wet_fraction: float
    radius_m: float | None = None
    half_size_m: tuple[float, float] | None = None

    def covers(self, xy_P: np.ndarray) -> np.ndarray:
        """Which of the points (N x 2, plate frame) lie over the support."""
        if self.half_size_m is not None:
            hx, hy = self.half_size_m
            return (np.abs(xy_P[:, 0]) <= hx) & (np.abs(xy_P[:, 1]) <= hy)
        return xy_P[:, 0] ** 2 + xy_P[:, 1] ** 2 <= self.radius_m**2

    def edge_distance(self, xy_P: np.ndarray) -> np.ndarray:
        """How far each point (N x 2, plate frame) must move for :meth:`covers` to change
        (at least; for the rectangle, the nearer of its two pairs of edges)."""
        if self.half_size_m is not None:
            hx, hy = self.half_size_m
            return np.minimum(np.abs(hx - np.abs(xy_P[:, 0])), np.abs(hy - np.abs(xy_P[:, 1])))
        return np.abs(self.radius_m - np.hypot(xy_P[:, 0], xy_P[:, 1]))


def _unit(q_wxyz) -> tuple[float, float, float, float]:
    """The quaternion [w, x, y, z] (floats, not necessarily unit) scaled to unit length."""
    w, x, y, z = q_wxyz
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


def _rotation(q_wxyz) -> np.ndarray:
    """R_WB of the body orientation given as a (not necessarily unit) quaternion [w, x, y, z]."""
    w, x, y, z = _unit([float(c) for c in q_wxyz])
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# Rounding in the film's arithmetic is ~1e-17 m on a piece's ~0.1 m; the slack is this much
# smaller than the margins computed, so a rounding can never flip a test the slack covers.
SLACK_ROUNDING = 1e-9


@dataclass(frozen=True)
class _Evaluation:
    """The film's value at one food pose, and how far the pose may move before the wetted
    samples can change: ``slack_m`` for a sample's position, ``slack_cos`` for a facet's
    facing test (n . z_P, moved at most by the rotation's 2 sin(angle / 2))."""

    q_wxyz: tuple[float, float, float, float]  # unit
    p_WO: tuple[float, float, float]
    slack_m: float
    slack_cos: float
    value: np.ndarray

    def holds_at(self, q_wxyz, p_WO, radius_m: float) -> bool:
        """Whether the pose (q_wxyz, p_WO; sequences of floats) is within the slack: then
        every sample's tests give what they gave here, so the film's value is this one, bit
        for bit."""
        w0, x0, y0, z0 = self.q_wxyz
        w, x, y, z = _unit(q_wxyz)
        # The vector part of conj(q0) * q: its norm is sin(angle / 2) of the rotation between.
        vx = w0 * x - w * x0 - (y0 * z - z0 * y)
        vy = w0 * y - w * y0 - (z0 * x - x0 * z)
        vz = w0 * z - w * z0 - (x0 * y - y0 * x)
        turn = 2.0 * math.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin(angle / 2)
        (px, py, pz), (px0, py0, pz0) = p_WO, self.p_WO
        dx, dy, dz = px - px0, py - py0, pz - pz0
        shift = math.sqrt(dx * dx + dy * dy + dz * dz) + turn * radius_m
        return shift < self.slack_m and turn < self.slack_cos


class WetAdhesion(LeafSystem):
    """Latches the film's pull on the food from its pose at the start of each step."""

    def __init__(self, plant, food_body, face: FaceSamples, X_WP, supports: list[FilmSupport],
                 food_fraction: float, reach_m: float,
                 config: AdhesionConfig = AdhesionConfig()):  # fmt: skip
        """``X_WP``: the plate frame (its z is the supports' normal); ``reach_m``: how far
        from a support a face stays wetted (:meth:`AdhesionConfig.reach_m`)."""
        super().__init__()
        self._body_index = food_body.index()
        self._R_PW = np.array(X_WP.rotation().matrix()).T
        self._p_WP = np.array(X_WP.translation())
        self._n_W = self._R_PW[2]  # the plate's normal, in W
        self._n_W_tuple = tuple(self._n_W.tolist())
        self._p_WP_tuple = tuple(self._p_WP.tolist())
        self._output_key, self._output_value = None, None
        self._all_supports = list(supports)
        self.set_food(face, food_fraction, reach_m)
        self._pressure = config.film_pressure_pa
        self._facing_cos = config.facing_cos
        # The food's own state [quaternion wxyz, p_WBo, velocities]: a 13-vector is far
        # cheaper to evaluate from Python than the pose list of every body.
        self._food_state = self.DeclareVectorInputPort(
            "food_state", plant.num_multibody_states(food_body.model_instance())
        )
        # State: force on the food in W (3), application point in the food's frame (3).
        self._state = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(plant.time_step(), 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._output,
            prerequisites_of_calc={self.xd_ticket()},
        )

    def set_food(self, face: FaceSamples, food_fraction: float, reach_m: float) -> None:
        """Wet this piece: its surface samples, wetted fraction and reach (the body stays
        the same; see Station.load_food)."""
        self._face = face
        self._supports = [s for s in self._all_supports if s.wet_fraction * food_fraction > 0.0]
        self._food_fraction = float(food_fraction)
        self._reach = float(reach_m)
        # Above this height of its origin over the plate frame no sample of the piece can
        # be within reach of a support (the bound skips the film's arithmetic in the lift).
        radius = float(np.max(np.linalg.norm(face.p_O, axis=1))) if len(face.p_O) else 0.0
        top = max((s.height_P_m for s in self._supports), default=-np.inf)
        self._dry_above_P_m = top + self._reach + radius + 1e-6
        self._radius_m = radius
        self._last: _Evaluation | None = None  # the last full evaluation, for this piece

    @property
    def face(self) -> FaceSamples:
        """The samples of the food's surface the film is evaluated on."""
        return self._face

    @property
    def reach_m(self) -> float:
        """How far from a support the food's surface stays wetted."""
        return self._reach

    def force_W(self, context) -> np.ndarray:
        """The film's current pull on the food (world frame), N."""
        return np.array(context.get_discrete_state(self._state).get_value()[:3])

    def wetted(self, q_wxyz, p_WO) -> tuple[np.ndarray, np.ndarray]:
        """(indices of the wetted surface samples, their wetted fractions) at the food pose
        (quaternion wxyz, p_WO)."""
        index, fraction, _, _ = self._wetted_with_slack(q_wxyz, p_WO)
        return index, fraction

    def _wetted_with_slack(self, q_wxyz, p_WO):
        """:meth:`wetted`, and (slack_m, slack_cos): how far its tests are from changing
        (see :class:`_Evaluation`)."""
        face = self._face
        R_PO = self._R_PW @ _rotation(q_wxyz)
        facing_test = face.facet_normals_O @ R_PO[2]
        facing = facing_test <= -self._facing_cos
        slack_cos = float(np.min(np.abs(facing_test + self._facing_cos))) - SLACK_ROUNDING
        candidates = np.flatnonzero(facing[face.facet])
        if candidates.size == 0:
            return candidates, np.zeros(0), math.inf, slack_cos
        p_PO = self._R_PW @ (np.asarray(p_WO, dtype=float) - self._p_WP)
        p_P = face.p_O[candidates] @ R_PO.T + p_PO
        fraction = np.zeros(candidates.size)
        slack_m = math.inf
        for support in self._supports:
            height = p_P[:, 2] - support.height_P_m
            wet = (height <= self._reach) & support.covers(p_P[:, :2])
            fraction = np.where(wet, np.maximum(fraction, support.wet_fraction), fraction)
            margin = np.minimum(np.abs(self._reach - height), support.edge_distance(p_P[:, :2]))
            slack_m = min(slack_m, float(np.min(margin)))
        keep = fraction > 0.0
        index, fraction = candidates[keep], fraction[keep] * self._food_fraction
        return index, fraction, slack_m - SLACK_ROUNDING, slack_cos

    def _update(self, context, discrete_state) -> None:
        q = self._food_state.Eval(context)
        value = np.zeros(6)
        pose = q[:7].tolist()  # floats: cheaper than numpy for these few operations
        (nx, ny, nz), (px, py, pz) = self._n_W_tuple, self._p_WP_tuple
        x, y, z = pose[4:]
        if nx * (x - px) + ny * (y - py) + nz * (z - pz) > self._dry_above_P_m:
            discrete_state.get_mutable_vector(self._state).SetFromVector(value)
            return
        last = self._last
        if last is not None and last.holds_at(pose[:4], pose[4:], self._radius_m):
            # The piece has moved less than any sample's distance from a test's threshold
            # (a resting piece: most steps): the same samples are wetted, the same value.
            discrete_state.get_mutable_vector(self._state).SetFromVector(last.value)
            return
        index, fraction, slack_m, slack_cos = self._wetted_with_slack(q[:4], q[4:7])
        if index.size:
            weights = fraction * self._face.area_m2[index]
            total = float(weights.sum())
            value[:3] = -self._pressure * total * self._n_W
            value[3:] = weights @ self._face.p_O[index] / total  # wetted centroid, frame O
        self._last = _Evaluation(_unit(pose[:4]), tuple(pose[4:]), slack_m, slack_cos, value)
        discrete_state.get_mutable_vector(self._state).SetFromVector(value)

    def _output(self, context, output) -> None:
        x = context.get_discrete_state(self._state).get_value()
        key = x.tobytes()
        if key != self._output_key:  # the same state gives the same force: made once
            applied = ExternallyAppliedSpatialForce()
            applied.body_index = self._body_index
            applied.p_BoBq_B = np.array(x[3:])
            applied.F_Bq_W = SpatialForce(np.zeros(3), np.array(x[:3]))
            self._output_key, self._output_value = key, [applied]
        output.set_value(self._output_value)
