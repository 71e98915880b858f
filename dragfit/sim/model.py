"""The planar multi-arm swimmer (docs/model.md section 5): parameters, masses and chain kinematics.

Bodies are numbered 0 (the main body), then arm 0 segments 1..n (base to tip), arm 1 segments
1..n, and so on: ``n_body = 1 + n_arm * n``. Everything here is in the swimmer (body) frame:
x forward along the body axis, y to the left, origin at the body's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dragfit.errors import InputError
from dragfit.geometry import ArmParameters
from dragfit.water import DENSITY


@dataclass(frozen=True)
class ArmMount:
    """Where and how one arm is attached to the main body.

    anchor : (float, float)
        Base of the arm in the body frame. [m]
    rest_angle : float
        Direction of the arm at phi = 0, from the body's +x axis. [rad] pi: trailing behind.
    sense : int
        +1 if positive joint angles turn the arm clockwise seen from +z (outward for a left arm,
        anchor at +y), -1 for the mirror image (the right arm). [-]
    """

    anchor: tuple[float, float]
    rest_angle: float = math.pi
    sense: int = 1

    def __post_init__(self):
        if self.sense not in (1, -1):
            raise InputError(f"ArmMount.sense: expected +1 or -1, got {self.sense!r}")
        if len(self.anchor) != 2 or not all(math.isfinite(a) for a in self.anchor):
            raise InputError(f"ArmMount.anchor: expected two finite coordinates [m], got {self.anchor!r}")


#: The paper's two arms at the body's rear corners, L/2 apart (Section II-A), mirror images.
TWO_ARMS = (ArmMount((-0.025, 0.05), math.pi, 1), ArmMount((-0.025, -0.05), math.pi, -1))


@dataclass(frozen=True)
class SwimmerParameters:
    """Dimensions, densities and arm mounts of the planar swimmer. [SI]

    arm : ArmParameters
        Arm geometry: D, tip ratio, L = length_ratio D, n_segments. Default ArmParameters()
        (D = 0.02 m, L = 0.2 m, 10 segments).
    body_length, body_width, body_height : float
        The main body block, axial x lateral x vertical. [m] Defaults 0.05, 0.10, 0.02.
    body_density, arm_density : float
        [kg/m^3] Default 1000 (neutrally buoyant in water).
    mounts : tuple of ArmMount
        The arms. Default: the paper's two mirrored arms at (-0.025, +-0.05) m.
    """

    arm: ArmParameters = field(default_factory=ArmParameters)
    body_length: float = 0.05
    body_width: float = 0.10
    body_height: float = 0.02
    body_density: float = DENSITY  # neutrally buoyant in water
    arm_density: float = DENSITY
    mounts: tuple = TWO_ARMS

    def __post_init__(self):
        for name in ("body_length", "body_width", "body_height", "body_density", "arm_density"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"{name}: expected a positive finite number, got {value!r}")
        if len(self.mounts) < 1 or not all(isinstance(m, ArmMount) for m in self.mounts):
            raise InputError(f"mounts: expected one or more ArmMount, got {self.mounts!r}")

    @property
    def L(self) -> float:
        """Arm length. [m]"""
        return self.arm.L

    @property
    def n_segments(self) -> int:
        return int(self.arm.n_segments)

    @property
    def n_arms(self) -> int:
        return len(self.mounts)

    @property
    def n_bodies(self) -> int:
        return 1 + self.n_arms * self.n_segments


def segment_diameters(arm: ArmParameters) -> np.ndarray:
    """Return the centre diameters d_i = D (1 - (1 - tip) (i - 1/2) / n), i = 1..n. [m]

    d : (n,) float
    """
    n = int(arm.n_segments)
    return arm.D * (1.0 - (1.0 - arm.tip_ratio) * (np.arange(n) + 0.5) / n)


def body_masses(params: SwimmerParameters) -> tuple[np.ndarray, np.ndarray]:
    """Return the mass [kg] and planar inertia about the centre [kg m^2] of every body.

    mass, inertia : (n_body,) float
        Body 0 is the block, m (a^2 + b^2) / 12; segments are solid cylinders of length l and
        diameter d_i, m (3 (d/2)^2 + l^2) / 12 about a vertical axis through the centre.
    """
    a, b = params.body_length, params.body_width
    m_body = params.body_density * a * b * params.body_height
    l = params.arm.segment_length
    d = segment_diameters(params.arm)
    m_seg = params.arm_density * math.pi * d**2 / 4.0 * l
    j_seg = m_seg * (3.0 * (d / 2.0) ** 2 + l**2) / 12.0
    mass = np.concatenate([[m_body], np.tile(m_seg, params.n_arms)])
    inertia = np.concatenate([[m_body * (a**2 + b**2) / 12.0], np.tile(j_seg, params.n_arms)])
    return mass, inertia


def arm_angles(params: SwimmerParameters, values, n_time_dims: int = 1) -> np.ndarray:
    """Return a gait's joint values as (..., n_arm, n): a (t..., n) array (the same values on
    every arm, mirror symmetry) is repeated over the arms, a (t..., n_arm, n) one is kept."""
    values = np.asarray(values, dtype=float)
    if values.ndim == n_time_dims + 1:
        return np.repeat(values[..., None, :], params.n_arms, axis=-2)
    if values.ndim == n_time_dims + 2 and values.shape[-2] == params.n_arms:
        return values
    raise InputError(f"gait: expected joint values of shape (n_t, {params.n_segments}) or "
                     f"(n_t, {params.n_arms}, {params.n_segments}), got {values.shape}")


def chain_kinematics(params: SwimmerParameters, phi, phi_dot):
    """Return the shape of the swimmer in its body frame for given joint angles and rates.

    phi, phi_dot : (..., n_arm, n) float
        Joint angles [rad] and rates [rad/s]; phi_1 is body to segment 1, phi_i segment i-1 to i.
        (:func:`arm_angles` spreads a gait's per-joint values over the arms.)

    Returns ``(centre, centre_dot, tangent, angle_dot)``:

    centre : (..., n_body, 2) float
        Centre of every body relative to the main body's centre. [m]
    centre_dot : (..., n_body, 2) float
        Its rate of change due to the shape alone (body frame held still). [m/s]
    tangent : (..., n_body, 2) float
        Unit axis of every body: +x for the main body, base-to-tip for segments. [-]
    angle_dot : (..., n_body) float
        Angular velocity of every body relative to the main body. [rad/s]
    """
    n = params.n_segments
    phi, phi_dot = np.asarray(phi, dtype=float), np.asarray(phi_dot, dtype=float)
    if phi.ndim < 2 or phi.shape[-2:] != (params.n_arms, n) or phi.shape != phi_dot.shape:
        raise InputError(f"joint angles: expected (..., {params.n_arms}, {n}) arrays of equal shape, "
                         f"got {phi.shape} and {phi_dot.shape}")
    rest = np.array([m.rest_angle for m in params.mounts])[:, None]
    sense = np.array([m.sense for m in params.mounts], dtype=float)[:, None]
    anchor = np.array([m.anchor for m in params.mounts], dtype=float)          # (n_arm, 2)
    # segment direction angle in the body frame: rest - sense * (phi_1 + ... + phi_j)
    alpha = rest - sense * np.cumsum(phi, axis=-1)                            # (..., n_arm, n)
    alpha_dot = -sense * np.cumsum(phi_dot, axis=-1)
    e = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)                     # (..., n_arm, n, 2)
    e_perp = np.stack([-e[..., 1], e[..., 0]], axis=-1)
    l = params.arm.segment_length
    # centre_j = anchor + l (e_1 + ... + e_{j-1}) + l/2 e_j, and its time derivative
    joints = np.cumsum(e, axis=-2) - e
    centre = anchor[:, None, :] + l * (joints + 0.5 * e)
    de = e_perp * alpha_dot[..., None]
    centre_dot = l * (np.cumsum(de, axis=-2) - 0.5 * de)
    lead = phi.shape[:-2]
    flat = lead + (params.n_arms * n,)
    body_c = np.zeros(lead + (1, 2))
    body_t = np.broadcast_to(np.array([1.0, 0.0]), lead + (1, 2))
    return (np.concatenate([body_c, centre.reshape(flat + (2,))], axis=-2),
            np.concatenate([body_c, centre_dot.reshape(flat + (2,))], axis=-2),
            np.concatenate([body_t, e.reshape(flat + (2,))], axis=-2),
            np.concatenate([np.zeros(lead + (1,)), alpha_dot.reshape(flat)], axis=-1))


def momentum_map(centre, tangent, centre_dot, angle_dot, mass, inertia, added_T=None, added_N=None,
                 added_J=None):
    """Return the locked inertia and the shape momentum of the swimmer, about the body centre.

    The total momentum in the body frame (p_x, p_y [kg m/s], h [kg m^2/s] about the body
    centre) is ``matrix @ (u_x, u_y, omega) + shape_momentum`` for a body twist (u, omega).
    Body k moves with w_k = u + omega J c_k + c_dot_k, Omega_k = omega + angle_dot_k, and
    carries m_k w_k (plus added mass along its tangent and normal) and (I_k + J_k) Omega_k.

    centre, tangent, centre_dot : (..., n_body, 2) float
        From :func:`chain_kinematics`. [m], [-], [m/s]
    angle_dot : (..., n_body) float  [rad/s]
    mass, inertia : (n_body,) float  [kg], [kg m^2]
    added_T, added_N, added_J : (n_body,) float or None
        Added mass along the tangent and the normal [kg], added rotational inertia [kg m^2].

    Returns ``matrix`` (..., 3, 3) [kg, kg m, kg m^2] and ``shape_momentum`` (..., 3).
    """
    zero = np.zeros_like(mass)
    aT = zero if added_T is None else np.asarray(added_T, float)
    aN = zero if added_N is None else np.asarray(added_N, float)
    J = inertia + (zero if added_J is None else np.asarray(added_J, float))
    tx, ty = tangent[..., 0], tangent[..., 1]
    # translational inertia m I + aT t t^T + aN n n^T, n = (-ty, tx)
    mxx = mass + aT * tx * tx + aN * ty * ty
    myy = mass + aT * ty * ty + aN * tx * tx
    mxy = (aT - aN) * tx * ty
    rx, ry = centre[..., 0], centre[..., 1]
    # A_k^T S_k A_k summed over bodies, A_k mapping the body twist to the centre twist of k
    m02 = mxy * rx - mxx * ry
    m12 = myy * rx - mxy * ry
    m22 = mxx * ry * ry - 2.0 * mxy * rx * ry + myy * rx * rx + J
    entries = [e.sum(axis=-1) for e in (mxx + 0 * rx, mxy + 0 * rx, m02, myy + 0 * rx, m12, m22)]
    a, b, c, d, e, f = entries
    matrix = np.stack([np.stack([a, b, c], -1), np.stack([b, d, e], -1), np.stack([c, e, f], -1)], -2)
    qx = mxx * centre_dot[..., 0] + mxy * centre_dot[..., 1]
    qy = mxy * centre_dot[..., 0] + myy * centre_dot[..., 1]
    h = rx * qy - ry * qx + J * angle_dot
    return matrix, np.stack([qx.sum(-1), qy.sum(-1), h.sum(-1)], axis=-1)
