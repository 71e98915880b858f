"""A coefficient table's law (1) on a PyElastica Cosserat rod, and the base rotation of eq. (3) (issue 23).

PyElastica (``pip install 'dragfit[elastica]'``, pyelastica 1.0) integrates a rod of n_e
elements explicitly (position Verlet). This module gives it dragfit's fluid forces:

:class:`TableForcing` (a ``NoForces``)
    The table's segment i (length l_i, base to tip along the rod's rest arclength) owns the
    elements between its end nodes. Its force is law (1) (docs/model.md section 4) with its own
    coefficients, F_T = -lambda_T,i sgn(v_T) v_T^2 along the tangent t and -lambda_N,i |v_perp| v_perp
    against v_perp, the velocity's part perpendicular to t; lambda [kg/m = N/(m/s)^2] per segment.
    In planar motion v_perp = v_N n and this is eq. (1) exactly; out of the plane it takes
    lambda_N the same in every direction perpendicular to the arm (the CFD measured it in the
    plane of rotation only). The formula is :func:`dragfit.identify.synthetic.drag_law_forces`,
    the one ``dragfit validate`` evaluates. Element e (rest length l_e) of segment i receives
    (l_e / l_i) of a segment force, half on each of its nodes; where that force is evaluated:

    ``velocity="segment"`` (default)
        once per segment, at the segment's centre: v = the mean of its end nodes' velocities,
        t = its chord's direction. For a rigid arm this is the rigid chain of docs/model.md
        section 5 exactly: the force and, distributed uniformly along the straight segment,
        its moment. It is how the coefficients were identified (lambda = F / v^2 at the centre
        velocity, Section IV), so the table's forces are reproduced segment by segment.
    ``velocity="element"``
        on every element at its own velocity (the mean of its nodes') and tangent: local strip
        theory with the coefficient lambda_i / l_i per length. On a rigid rotation about the
        base this gives segment i the force of law (1) times mean(z_e^2) / z_c^2 (z the
        distance from the axis, z_c the segment centre's), the continuous limit
        1 + l_i^2 / (12 z_c^2): 1.33 on segment 1, 1.04 on segment 2, 1.0009 on segment 10 of
        ten equal segments, which the identification did not see.

    Added mass is not a force here: as an explicit force, -m_a times a lagged acceleration,
    it is unstable once m_a exceeds the rod's own mass (the step's amplification factor is
    -m_a / m), and the table's m_a,N is 1.15-2.2 times the displaced water, so at least the mass of a
    neutrally buoyant arm. :func:`lump_added_mass` adds it to the rod's node masses instead,
    which is exact in the normal direction, and on a straight arm turning about its base also
    gives the tangential +m_a omega v_N of -d/dt (m_a v_N n); beyond that it adds
    -m_a d(v_T t)/dt, an added mass along the arm that slender-body theory does not have (small
    while v_T is: the arm hardly stretches).

    ``model=``: any other sum of terms of :mod:`dragfit.laws` (a :class:`~dragfit.laws.FluidModel`
    over the table's segments, e.g. the table's best): each line's force is then the model's drag
    row (:func:`dragfit.laws.formulas.drag_force`) in the plane of the motion (normal n = e_z x t,
    the CFD's), with its memory state per line advanced at every call by
    :func:`~dragfit.laws.formulas.state_step` over the time since the last call at the current
    velocity; the part of the velocity out of that plane keeps law (1)'s normal drag. The model's
    added-mass term is inertia here too: :func:`lump_added_mass` carries it.

:class:`PrescribedBaseRotation` (a ``ConstraintBase``)
    The base node held at its place and the first element turned by theta(t) of a dragfit
    motion (:mod:`dragfit.cfd.motion`: sculling, eq. (3), oscillation, impulsive) about an axis
    through the base node, the CFD experiment of docs/model.md section 2.

Importing this module does not need PyElastica; using either class without it raises
:class:`~dragfit.errors.SolverNotFoundError` with the install command.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dragfit.errors import InputError, SolverNotFoundError
from dragfit.identify.synthetic import drag_law_forces
from dragfit.laws import formulas
from dragfit.laws.base import state_steps

try:  # optional: dragfit[elastica]; the classes below fail on use, with the install command
    import elastica
except ImportError:  # pragma: no cover - exercised by tests/sim/test_elastica.py in a subprocess
    elastica = None

VELOCITIES = ("segment", "element")
#: Relative mismatch allowed between the rod's and the table's lengths and segment ends. [-]
LENGTH_TOLERANCE = 1e-9
INSTALL = "PyElastica is not installed; expected 'pip install dragfit[elastica]' (pyelastica 1.0)"


def require_elastica():
    """Return the ``elastica`` module; SolverNotFoundError with the install command if it is missing."""
    if elastica is None:
        raise SolverNotFoundError(INSTALL)
    return elastica


def segment_nodes(rest_lengths, segment_lengths) -> np.ndarray:
    """Return the node index at each segment end : (n_segment + 1,) int, 0 first.

    rest_lengths : (n_e,) float  the rod's element rest lengths, base to tip [m];
    segment_lengths : (n,) float  the table's l_i, base to tip [m].
    InputError unless the rod is as long as the arm and every segment ends on a node.
    """
    s_nodes = np.concatenate([[0.0], np.cumsum(np.asarray(rest_lengths, dtype=float))])
    s_ends = np.concatenate([[0.0], np.cumsum(np.asarray(segment_lengths, dtype=float))])
    scale = s_ends[-1]
    if abs(s_nodes[-1] - scale) > LENGTH_TOLERANCE * scale:
        raise InputError(f"rod: length {s_nodes[-1]:.9g} m; expected the table's arm length {scale:.9g} m")
    index = np.searchsorted(s_nodes, s_ends - LENGTH_TOLERANCE * scale)
    index = np.minimum(index, s_nodes.size - 1)
    off = np.abs(s_nodes[index] - s_ends) > LENGTH_TOLERANCE * scale
    if off.any() or np.any(np.diff(index) < 1):
        raise InputError(f"rod: {rest_lengths.size} elements; expected every segment end of the table at a node "
                         f"(e.g. a multiple of {len(segment_lengths)} equal elements)")
    return index


@numba.njit(cache=True)
def _split(velocity, tangent):
    """(v_T (k,), |v_perp| (k,), v_perp / |v_perp| (3, k)) of velocities (3, k) [m/s] on unit tangents (3, k).

    v_T = v . t, v_perp = v - v_T t: law (1)'s tangential and normal parts (the unit vector 0 where
    v_perp is).
    """
    k = velocity.shape[1]
    v_T, speed, unit = np.empty(k), np.empty(k), np.zeros((3, k))
    for j in range(k):
        v_T[j] = velocity[0, j] * tangent[0, j] + velocity[1, j] * tangent[1, j] + velocity[2, j] * tangent[2, j]
        s = 0.0
        for a in range(3):
            unit[a, j] = velocity[a, j] - v_T[j] * tangent[a, j]
            s += unit[a, j] * unit[a, j]
        speed[j] = math.sqrt(s)
        if speed[j] > 0.0:
            for a in range(3):
                unit[a, j] /= speed[j]
    return v_T, speed, unit


@numba.njit(cache=True)
def _segment_lines(x, v, ends):
    """Each segment's centre velocity (mean of its end nodes') and chord direction : (3, n) each."""
    n = ends.size - 1
    velocity, tangent = np.empty((3, n)), np.empty((3, n))
    for i in range(n):
        a, b = ends[i], ends[i + 1]
        s = 0.0
        for c in range(3):
            velocity[c, i] = 0.5 * (v[c, a] + v[c, b])
            tangent[c, i] = x[c, b] - x[c, a]
            s += tangent[c, i] * tangent[c, i]
        s = math.sqrt(s)
        for c in range(3):
            tangent[c, i] /= s
    return velocity, tangent


@numba.njit(cache=True)
def _spread(F_N, F_T, tangent, unit, line_of, weight, segment_of, elements, segments, external):
    """Element forces weight_e (F_T t + F_N unit) of line line_of[e], half to each node; their segment sums."""
    segments[:] = 0.0
    for e in range(weight.size):
        j = line_of[e]
        for c in range(3):
            f = weight[e] * (F_T[j] * tangent[c, j] + F_N[j] * unit[c, j])
            elements[c, e] = f
            segments[c, segment_of[e]] += f
            external[c, e] += 0.5 * f
            external[c, e + 1] += 0.5 * f


_NoForces = elastica.NoForces if elastica is not None else object
_ConstraintBase = elastica.ConstraintBase if elastica is not None else object


class TableForcing(_NoForces):
    """Law (1) of a coefficient table on a rod's elements, per segment by arclength (module docstring).

    table : a CoefficientTable (``lambda_N``, ``lambda_T`` [kg/m] and ``segments["l"]`` [m], base to tip)
    velocity : ``"segment"`` (default) or ``"element"``: where the law is evaluated.
    model : a :class:`~dragfit.laws.FluidModel` over the table's segments (default: law (1) of the
        table); stroke_rad : the motion's angle between reversals [rad], for a memory whose relaxation
        is a fraction of the stroke (each segment's stroke is it times the centre's distance from the base).

    ``simulator.add_forcing_to(rod).using(TableForcing, table=table)``. After each force
    evaluation, ``segment_forces`` : (3, n) float holds every segment's force [N] (the sum
    over its elements) and ``element_forces`` : (3, n_e) float each element's [N].
    """

    def __init__(self, table, velocity: str = "segment", model=None, stroke_rad: float = 0.0):
        require_elastica()
        super().__init__()
        if velocity not in VELOCITIES:
            raise InputError(f"velocity: {velocity!r}; expected one of {', '.join(VELOCITIES)}")
        self.velocity = velocity
        self.lambda_N = np.asarray(table.lambda_N, dtype=float)
        self.lambda_T = np.asarray(table.lambda_T, dtype=float)
        self.segment_lengths = np.asarray(table.segments["l"], dtype=float)
        if model is not None and model.n != self.lambda_N.size:
            raise InputError(f"model {model.name!r}: {model.n} segments; the table has {self.lambda_N.size}")
        radius = np.cumsum(self.segment_lengths) - 0.5 * self.segment_lengths   # from the base, along the arm
        self.rows = None if model is None else model.rows(float(stroke_rad) * radius, radius)
        self.ends = None
        self.segment_forces = np.zeros((3, self.lambda_N.size))
        self.element_forces = None
        self.state = None    # the memory state per line [m/s], and the time it is at [s]
        self.state_time = 0.0

    def _map(self, system):
        """Fix the element-to-segment map from the rod's rest lengths (on the first call)."""
        self.ends = segment_nodes(system.rest_lengths, self.segment_lengths)
        counts = np.diff(self.ends)
        self.segment_of = np.repeat(np.arange(counts.size), counts)              # (n_e,)
        self.weight = system.rest_lengths / self.segment_lengths[self.segment_of]  # l_e / l_i
        self.line_of = self.segment_of if self.velocity == "segment" else np.arange(self.segment_of.size)
        self.line_lambda = ((self.lambda_N, self.lambda_T) if self.velocity == "segment" else
                            (self.lambda_N[self.segment_of], self.lambda_T[self.segment_of]))
        self.element_forces = np.zeros((3, self.segment_of.size))
        if self.rows is not None:
            self.line_rows = self.rows if self.velocity == "segment" else self.rows[self.segment_of]
            self.state = np.zeros(self.line_rows.shape[0])

    def apply_forces(self, system, time: np.float64 = np.float64(0.0)) -> None:
        if self.ends is None:
            self._map(system)
        x, v = system.position_collection, system.velocity_collection
        if self.velocity == "segment":
            velocity, tangent = _segment_lines(x, v, self.ends)
        else:
            velocity, tangent = 0.5 * (v[:, :-1] + v[:, 1:]), np.ascontiguousarray(system.tangents)
        if self.rows is None:
            v_T, speed, unit = _split(velocity, tangent)
            F_N, F_T = drag_law_forces(*self.line_lambda, speed, v_T)
        else:
            F_N, F_T, unit = self._model_forces(velocity, tangent, float(time))
        _spread(F_N, F_T, tangent, unit, self.line_of, self.weight, self.segment_of, self.element_forces,
                self.segment_forces, system.external_forces)

    def _model_forces(self, velocity, tangent, time: float):
        """Return (|F_perp| (k,), F_T (k,), unit (3, k)) of the model on lines of ``velocity``, ``tangent`` (3, k),
        its memory state first advanced from its time to ``time`` [s] at the current velocity."""
        normal = np.stack([-tangent[1], tangent[0], np.zeros(tangent.shape[1])])
        normal /= np.maximum(np.linalg.norm(normal, axis=0), 1e-300)      # e_z x t, in the plane of the motion
        binormal = np.cross(tangent.T, normal.T).T
        v_T, v_N, v_B = ((velocity * axis).sum(axis=0) for axis in (tangent, normal, binormal))
        rows = self.line_rows
        h = time - self.state_time
        if h > 0 and np.any(rows[:, 5:] != 0):
            self.state = state_steps(self.state, v_T, v_N, rows[:, 5:], h)
        self.state_time = max(self.state_time, time)
        F_T, F_N = formulas.drag_force(v_T, v_N, self.state, *rows[:, :5].T)
        F_B = -self.line_lambda[0] * v_B * np.abs(v_B)                       # law (1) out of the plane
        perp = normal * F_N + binormal * F_B
        size = np.linalg.norm(perp, axis=0)
        return size, F_T, np.ascontiguousarray(perp / np.maximum(size, 1e-300))


def lump_added_mass(rod, table) -> np.ndarray:
    """Add the table's normal added mass to the rod's node masses; return the added node masses (n_e + 1,). [kg]

    Segment i's ``added_mass_N`` [kg] spread over its elements by l_e / l_i, half of each
    element's to each of its nodes (as PyElastica lumps the rod's own mass). Call before
    ``finalize()``. InputError if the table has no added mass.
    """
    m_a = getattr(table, "added_mass_N", None)
    if m_a is None:
        raise InputError(f"table {getattr(table, 'name', 'table')!r} has no added_mass_N; expected a table "
                         "identified with a sculling or oscillation case (docs/prescribed-motions.md section 3)")
    lengths = np.asarray(table.segments["l"], dtype=float)
    ends = segment_nodes(rod.rest_lengths, lengths)
    segment_of = np.repeat(np.arange(lengths.size), np.diff(ends))
    per_element = np.asarray(m_a, dtype=float)[segment_of] * rod.rest_lengths / lengths[segment_of]
    nodes = np.zeros(rod.mass.size)
    nodes[:-1] += 0.5 * per_element
    nodes[1:] += 0.5 * per_element
    rod.mass[:] += nodes
    return nodes


def rotation_matrices(axis, angle) -> np.ndarray:
    """Return the rotations by ``angle`` (k,) [rad] about the unit ``axis`` (3,) : (k, 3, 3) float (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    angle = np.asarray(angle, dtype=float).reshape(-1, 1, 1)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


class PrescribedBaseRotation(_ConstraintBase):
    """The base node held, the first element turned by a motion's theta(t) about ``axis`` through the node.

    ``simulator.constrain(rod).using(PrescribedBaseRotation, constrained_position_idx=(0,),
    constrained_director_idx=(0,), motion=motion)``.

    motion : a motion of :mod:`dragfit.cfd.motion` (``state(t) -> (theta [rad], omega [rad/s], _)``).
    axis : (3,) float  unit rotation axis, default +z (the CFD frame). [-]
    time_step, end_time : float, optional  [s]: the motion is then tabulated once on the half
        steps k dt / 2 up to the end time, where position Verlet asks for it (any other time
        evaluates ``motion.state``).

    The directors Q (rows d1, d2, d3) turn as Q(t) = Q0 R(theta)^T; the angular velocity in the
    element's frame is omega Q(t) axis = omega Q0 axis (R leaves its axis alone); the node's
    velocity is 0.
    """

    def __init__(self, position, director, *, motion, axis=(0.0, 0.0, 1.0), time_step=None, end_time=None,
                 **kwargs):
        require_elastica()
        super().__init__(**kwargs)
        self.position = np.array(position, dtype=float).reshape(3)
        self.director = np.array(director, dtype=float).reshape(3, 3)
        self.axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        self.spin = self.director @ self.axis          # the axis in the element's frame [-]
        self.motion = motion
        self.half = None
        if time_step is not None and end_time is not None:
            self.half = 0.5 * float(time_step)
            theta, omega, _ = motion.state(np.arange(int(math.ceil(end_time / self.half)) + 2) * self.half)
            self.grid = (np.asarray(theta, dtype=float), np.asarray(omega, dtype=float), self.directors(theta))

    def directors(self, theta) -> np.ndarray:
        """Return Q0 R(theta)^T : (k, 3, 3) float at the angles ``theta`` (k,) [rad]."""
        return np.einsum("ab,kcb->kac", self.director, rotation_matrices(self.axis, theta))

    def _index(self, time):
        if self.half is not None:
            k = int(round(float(time) / self.half))
            if k < self.grid[0].size and abs(float(time) - k * self.half) <= 1e-6 * self.half:
                return k
        return None

    def state(self, time) -> tuple[float, float]:
        """Return (theta [rad], omega [rad/s]) at ``time`` [s]."""
        k = self._index(time)
        if k is not None:
            return float(self.grid[0][k]), float(self.grid[1][k])
        theta, omega, _ = self.motion.state(np.array([float(time)]))
        return float(theta[0]), float(omega[0])

    def constrain_values(self, system, time) -> None:
        k = self._index(time)
        system.position_collection[:, 0] = self.position
        director = self.grid[2][k] if k is not None else self.directors(self.state(time)[0])[0]
        system.director_collection[..., 0] = director

    def constrain_rates(self, system, time) -> None:
        system.velocity_collection[:, 0] = 0.0
        system.omega_collection[:, 0] = self.state(time)[1] * self.spin
