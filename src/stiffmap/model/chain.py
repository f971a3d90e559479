"""General 6R serial chains (a fixed transform and a joint axis per joint) beside DH rows.

A :class:`KinematicChain` is how URDF describes an arm: joint ``i`` sits at a fixed transform
``origin_i`` from the previous joint's frame and turns about a unit ``axis_i`` given in its own
frame, so ``F_i = F_{i−1} · origin_i · Rot(axis_i, q_i)`` with ``F_0`` the base (world) frame and
the TCP at ``F_6 · tool``. Its :meth:`~KinematicChain.fk` and :meth:`~KinematicChain.jacobian`
work on the chain directly (the NumPy reference for robots loaded from URDF).

:meth:`KinematicChain.to_dh` converts any such chain, exactly, to standard DH rows
``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`` with ``θ_i = sign_i · q_i + theta_offset_i``, a base
transform (world → DH frame 0) and a tool (DH frame 6 → TCP). The free choices of DH are made
canonically, so that an ortho-parallel arm with a spherical wrist comes out in the form the
closed-form IK expects (:func:`stiffmap.model.opw.opw_geometry`):

* DH ``z_{i−1}`` points along the chain's axis of joint ``i`` (``sign_i = +1``), except joint 1
  when its axis points down (reversed, ``sign_1 = −1``, so that frame 0 stands upright and the
  branch names keep their meaning) and joint 3 when axes 2 and 3 are antiparallel (reversed,
  ``sign_3 = −1``, so that ``α2 = 0``);
* frame 0 has its origin at the foot of the world origin on axis 1 and its x axis along the
  world x axis projected onto the plane normal to axis 1 (world y when axis 1 is within 30° of
  world x), so an
  upright arm standing at the world origin has a base that is a pure z offset or the identity;
* between parallel axes the common normal passes through the previous origin (``d_i = 0``);
* between intersecting axes ``x_i = ±z_{i−1} × z_i``, the sign giving ``θ_offset_i`` within
  ±90°, except ``x_5``, whose sign makes ``α5`` opposite to ``α4`` (the closed form's wrist);
* frame 6 is frame 5 moved along axis 6 to the origin of the chain's joint-6 frame
  (``a6 = α6 = θ_offset_6 = 0``); the tool takes whatever remains.

Ortho-parallel geometry with a spherical wrist (:meth:`KinematicChain.ortho_parallel_problem`)
is detected on the axis lines, within :data:`ANGLE_TOL` (sine of an angle) and
:data:`LENGTH_TOL_MM`: axes 1 ⟂ 2, 2 ∥ 3, 3 ⟂ 4, 4 ⟂ 5, 5 ⟂ 6, axes 4, 5 and 6 through one
point, axes 2 and 3 apart and the wrist centre off axis 3. Such a chain is converted with its
twists and wrist offsets snapped to their ideal values (``α ∈ {0, ±90°}``, ``a4 = a5 = d5 = 0``),
so the closed form solves the DH model exactly; :attr:`DHForm.deviation_mm` says how far that
idealisation moves the frames (rounding-level for a chain written with full precision).

Lengths in mm, angles in radians throughout.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from stiffmap.model.rotations import matrix_from_axis_angle, transform_from_dh
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ANGLE_TOL",
    "LENGTH_TOL_MM",
    "NEAR_PARALLEL",
    "DHForm",
    "KinematicChain",
]

#: Tolerance of the geometric ortho-parallel test: |sin| of an angle that should be 0 (parallel
#: axes) and |cos| of one that should be 90°.
ANGLE_TOL = 1e-5
#: Tolerance, mm, of the geometric test's distances (axes that should meet).
LENGTH_TOL_MM = 1e-3
#: Axes whose directions differ by less than this (|sin|) are treated as parallel, and lines
#: closer than this (mm) as intersecting, when a chain is converted exactly. Directions that
#: differ by rounding only (90° written as 1.5708 rad) would otherwise put the common normal
#: kilometres away; the conversion's deviation from the chain is measured either way.
_EXACT_PARALLEL = 1e-7
_EXACT_MEET_MM = 1e-9
#: Consecutive axes closer than this to parallel (|sin|) but not parallel are reported by
#: :meth:`KinematicChain.to_dh` (and taken as parallel on request).
NEAR_PARALLEL = 1e-3
#: Configurations (fixed, seeded) at which a conversion is checked against the chain.
_CHECK_Q = np.vstack([np.zeros(6), np.random.default_rng(20160).uniform(-np.pi, np.pi, (7, 6))])


def _frozen(values: ArrayLike, shape: tuple[int, ...], name: str = "value") -> NDArray[np.float64]:
    arr = np.array(real_array(values, name)).reshape(shape)
    arr.setflags(write=False)
    return arr


def _unit(v: NDArray) -> NDArray:
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class DHForm:
    """A chain written as standard DH rows (see the module docstring for the choices).

    Attributes
    ----------
    d, a, alpha, theta_offset
        ``(6,)`` DH rows: mm, mm, radians, radians.
    sign
        ``(6,)`` ±1: the DH joint angle is ``θ_i = sign_i · q_i + theta_offset_i`` with ``q``
        the chain's joint values.
    base
        ``(4, 4)`` world → DH frame 0 (``T_world_dh0``), mm.
    tool
        ``(4, 4)`` DH frame 6 → TCP, mm.
    closed_form
        True when the chain is ortho-parallel with a spherical wrist (the rows are then snapped
        to the closed form's ideal values).
    problem
        Why it is not, ``None`` when it is.
    deviation_mm, deviation_rad
        Largest difference between the frames of the DH model and of the chain, position (mm)
        and orientation (rad), at q = 0 and seven fixed random configurations.
    near_parallel
        Pairs of consecutive axes (1-based) that are within :data:`NEAR_PARALLEL` of parallel
        but not parallel: ``(i, i + 1, angle in rad)``. Their exact common normal lies far away
        (axis distance / angle), which can make an exact DH model lose every digit; with
        ``to_dh(snap_near_parallel=True)`` they were taken as parallel.
    """

    d: NDArray[np.float64]
    a: NDArray[np.float64]
    alpha: NDArray[np.float64]
    theta_offset: NDArray[np.float64]
    sign: NDArray[np.float64]
    base: NDArray[np.float64]
    tool: NDArray[np.float64]
    closed_form: bool
    problem: str | None
    deviation_mm: float
    deviation_rad: float
    near_parallel: tuple[tuple[int, int, float], ...] = ()

    def fk(self, q: ArrayLike, *, frames: bool = False) -> NDArray[np.float64]:
        """Poses of the DH model at the chain's joint values ``q (..., 6)``: the TCP
        ``(..., 4, 4)``, or with ``frames=True`` ``(..., 8, 4, 4)``: base, DH frames 1–6, TCP."""
        q = real_array(q, "q")
        links = transform_from_dh(self.sign * q + self.theta_offset, self.d, self.a, self.alpha)
        out = np.empty((*q.shape[:-1], 8, 4, 4))
        out[..., 0, :, :] = self.base
        for i in range(6):
            out[..., i + 1, :, :] = out[..., i, :, :] @ links[..., i, :, :]
        out[..., 7, :, :] = out[..., 6, :, :] @ self.tool
        return out if frames else out[..., 7, :, :]


@dataclass(frozen=True, eq=False)
class KinematicChain:
    """An immutable 6R chain: ``F_i = F_{i−1} · origins[i] · Rot(axes[i], q_i)``, TCP at
    ``F_6 · tool``, ``F_0`` the world (base link) frame.

    Attributes
    ----------
    origins
        ``(6, 4, 4)`` fixed transform from the previous joint's frame (the world for joint 1)
        to joint ``i``'s frame at ``q_i = 0``; translation in mm.
    axes
        ``(6, 3)`` unit joint axes, each in its joint's frame.
    tool
        ``(4, 4)`` joint-6 frame → TCP, mm.
    joint_names
        Names of the six joints (URDF names, or ``joint_1`` …).
    """

    origins: NDArray[np.float64]
    axes: NDArray[np.float64]
    tool: NDArray[np.float64]
    joint_names: tuple[str, ...] = field(default=tuple(f"joint_{i}" for i in range(1, 7)))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "origins", _frozen(self.origins, (6, 4, 4), "origins"))
        axes = np.array(real_array(self.axes, "axes")).reshape(6, 3)
        norms = np.linalg.norm(axes, axis=1)
        if not np.all(np.isfinite(norms) & (norms > 0)):
            raise ValueError("every joint axis must be a finite, non-zero vector")
        set_(self, "axes", _frozen(axes / norms[:, None], (6, 3)))
        set_(self, "tool", _frozen(self.tool, (4, 4), "tool"))
        if len(self.joint_names) != 6:
            raise ValueError("a chain has six joint names")
        set_(self, "joint_names", tuple(self.joint_names))

    @classmethod
    def from_dh(
        cls,
        d: ArrayLike,
        a: ArrayLike,
        alpha: ArrayLike,
        theta_offset: ArrayLike,
        *,
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
    ) -> KinematicChain:
        """The chain of DH rows (each ``(6,)``, mm and radians) with ``base`` (world → DH frame
        0) and ``tool`` (DH frame 6 → TCP), both ``(4, 4)`` (default identity). Joint ``i``'s
        frame is DH frame ``i − 1`` turned by ``theta_offset_i``; every axis is its z."""
        d, a, alpha = real_array(d, "d"), real_array(a, "a"), real_array(alpha, "alpha")
        off = real_array(theta_offset, "theta_offset")
        base = np.eye(4) if base is None else real_array(base, "base")
        tool = np.eye(4) if tool is None else real_array(tool, "tool")
        turn = transform_from_dh(off, 0.0, 0.0, 0.0)  # Rz(θ_offset), (6, 4, 4)
        links = transform_from_dh(0.0, d, a, alpha)  # Tz(d) Tx(a) Rx(α), (6, 4, 4)
        origins = np.empty((6, 4, 4))
        origins[0] = base @ turn[0]
        for i in range(1, 6):
            origins[i] = links[i - 1] @ turn[i]
        return cls(origins=origins, axes=np.tile([0.0, 0.0, 1.0], (6, 1)), tool=links[5] @ tool)

    # ------------------------------------------------------------------ kinematics
    def fk(self, q: ArrayLike, *, frames: bool = False) -> NDArray[np.float64]:
        """Forward kinematics in the world frame.

        Parameters
        ----------
        q
            ``(..., 6)`` joint values, radians.
        frames
            If true, return every frame.

        Returns
        -------
        ndarray
            ``(..., 4, 4)`` TCP pose; with ``frames=True`` ``(..., 8, 4, 4)``: the world
            (identity), the six joint frames ``F_1 … F_6`` (joint ``i`` turns about its own frame's
            axis ``axes[i − 1]``, through its origin), the TCP.
        """
        q = real_array(q, "q")
        if q.shape[-1:] != (6,):
            raise ValueError(f"q must have shape (..., 6), got {q.shape}")
        out = np.zeros((*q.shape[:-1], 8, 4, 4))
        out[..., 0, :, :] = np.eye(4)
        turn = np.zeros((*q.shape[:-1], 4, 4))
        turn[..., 3, 3] = 1.0
        for i in range(6):
            turn[..., :3, :3] = matrix_from_axis_angle(self.axes[i], q[..., i])
            out[..., i + 1, :, :] = out[..., i, :, :] @ self.origins[i] @ turn
        out[..., 7, :, :] = out[..., 6, :, :] @ self.tool
        return out if frames else out[..., 7, :, :]

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Geometric Jacobian of the TCP in the world frame, rows ``(vx, vy, vz, ωx, ωy, ωz)``:
        column ``i`` is ``(w_i × (p − o_i), w_i)`` with ``w_i`` joint ``i``'s axis and ``o_i``
        its frame's origin. ``q (..., 6)`` radians → ``(..., 6, 6)``, mm/rad and rad/rad."""
        f = self.fk(q, frames=True)
        w = np.einsum("...kij,kj->...ki", f[..., 1:7, :3, :3], self.axes)  # (..., 6, 3)
        o = f[..., 1:7, :3, 3]
        p = f[..., 7:8, :3, 3]
        jv = np.cross(w, p - o)
        return np.concatenate([np.swapaxes(jv, -1, -2), np.swapaxes(w, -1, -2)], axis=-2)

    def axis_lines(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The joint axes at ``q = 0`` in the world frame: points ``(6, 3)`` (mm; each joint
        frame's origin) and unit directions ``(6, 3)``."""
        f = self.fk(np.zeros(6), frames=True)
        return f[1:7, :3, 3].copy(), np.einsum("kij,kj->ki", f[1:7, :3, :3], self.axes)

    # ------------------------------------------------------------------ geometry
    def ortho_parallel_problem(
        self, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL_MM
    ) -> str | None:
        """``None`` when the chain is ortho-parallel with a spherical wrist within the
        tolerances (|sin| or |cos| of angles, mm), else the first condition that fails, as a
        phrase such as ``"axes 4 and 5 do not meet (12 mm apart)"``."""
        p, u = self.axis_lines()

        def angle_deg(i: int, j: int) -> float:
            return float(np.degrees(np.arccos(np.clip(abs(u[i] @ u[j]), 0.0, 1.0))))

        for i, j in ((0, 1), (2, 3), (3, 4), (4, 5)):
            if abs(u[i] @ u[j]) > angle_tol:
                return (
                    f"axes {i + 1} and {j + 1} are not perpendicular "
                    f"({angle_deg(i, j):.6g} degrees between them)"
                )
        if np.linalg.norm(np.cross(u[1], u[2])) > angle_tol:
            return f"axes 2 and 3 are not parallel ({angle_deg(1, 2):.6g} degrees between them)"
        gap45, _, on5_from4 = _closest(p[3], u[3], p[4], u[4])
        gap56, on5_from6, _ = _closest(p[4], u[4], p[5], u[5])
        if gap45 > length_tol:
            return f"axes 4 and 5 do not meet ({gap45:.6g} mm apart)"
        if gap56 > length_tol:
            return f"axes 5 and 6 do not meet ({gap56:.6g} mm apart)"
        centre_gap = float(np.linalg.norm(on5_from4 - on5_from6))
        if centre_gap > length_tol:
            return f"axes 4, 5 and 6 do not meet in one point ({centre_gap:.6g} mm apart)"
        if _distance_to_line(p[2], p[1], u[1]) <= length_tol:
            return "axes 2 and 3 coincide"
        if _distance_to_line(on5_from4, p[2], u[2]) <= length_tol:
            return "the wrist centre lies on axis 3"
        return None

    def to_dh(self, *, snap_near_parallel: bool = False) -> DHForm:
        """The chain as DH rows, base and tool (see the module docstring); exact, or snapped
        to the closed form's ideal geometry when the chain is ortho-parallel with a spherical
        wrist within :data:`ANGLE_TOL` and :data:`LENGTH_TOL_MM`. With
        ``snap_near_parallel``, consecutive axes within :data:`NEAR_PARALLEL` of parallel are
        taken as parallel (the deviation says what that costs); either way they are listed in
        :attr:`DHForm.near_parallel`."""
        problem = self.ortho_parallel_problem()
        opw = problem is None
        par_tol, meet_tol = (ANGLE_TOL, LENGTH_TOL_MM) if opw else (_EXACT_PARALLEL, _EXACT_MEET_MM)
        points, dirs = self.axis_lines()
        sign = np.ones(6)
        # DH z0 points up (world +z side) whatever the URDF's axis-1 direction, so that the
        # branch names (elbow up/down, shoulder front/back) keep their physical meaning; a
        # ROS-Industrial KUKA turns joint 1 about -z.
        if dirs[0][2] < 0:
            sign[0] = -1.0
        if np.linalg.norm(np.cross(dirs[1], dirs[2])) <= ANGLE_TOL and dirs[1] @ dirs[2] < 0:
            sign[2] = -1.0
        z = dirs * sign[:, None]

        # Frame 0: on axis 1 at the foot of the world origin, x from the world's x axis.
        o = [points[0] - (points[0] @ z[0]) * z[0]]
        x0 = np.array([1.0, 0.0, 0.0]) - z[0][0] * z[0]
        if np.linalg.norm(x0) < 0.5:
            x0 = np.array([0.0, 1.0, 0.0]) - z[0][1] * z[0]
        x = [_unit(x0)]
        rows = np.zeros((4, 6))  # d, a, alpha, theta_offset
        near: list[tuple[int, int, float]] = []
        for r in range(5):  # row r + 1 (1-based): frame r -> frame r + 1 on axis r + 2
            zp, op, xp, zn = z[r], o[r], x[r], z[r + 1]
            c = np.cross(zp, zn)
            sn = np.linalg.norm(c)
            if par_tol < sn <= NEAR_PARALLEL:
                near.append((r + 1, r + 2, float(np.arcsin(min(sn, 1.0)))))
            # Parallel: the common normal through the previous origin.
            if sn <= par_tol or (snap_near_parallel and sn <= NEAR_PARALLEL):
                foot = points[r + 1] + ((op - points[r + 1]) @ zn) * zn
                w = foot - op
                w = w - (w @ zp) * zp
                a = float(np.linalg.norm(w))
                xn = w / a if a > meet_tol else xp
                d = 0.0
                a = a if a > meet_tol else 0.0
            else:
                t, s = _closest_params(op, zp, points[r + 1], zn)
                normal = points[r + 1] + s * zn - (op + t * zp)
                gap = float(np.linalg.norm(normal))
                d = t
                if gap > meet_tol:
                    xn, a = normal / gap, gap
                else:  # intersecting: x = ±z_{r} × z_{r+1}
                    xn = c / sn
                    if r == 4 and abs(np.sin(rows[2, 3])) > 0.5:
                        xn = -np.sign(np.sin(rows[2, 3])) * xn  # α5 opposite to α4
                    elif xn @ xp < 0:
                        xn = -xn
                    a = 0.0 if opw else float(normal @ xn)
            rows[0, r], rows[1, r] = d, a
            rows[2, r] = np.arctan2(np.cross(zp, zn) @ xn, zp @ zn)
            rows[3, r] = np.arctan2(np.cross(xp, xn) @ zp, xp @ xn)
            o.append(op + d * zp + a * xn)
            x.append(xn)
        # Frame 6: frame 5 moved along axis 6 to the origin of the chain's joint-6 frame.
        rows[0, 5] = (points[5] - o[5]) @ z[5]
        if opw:
            d_, a_, al = rows[0], rows[1], rows[2]
            for r in (0, 2, 3):
                al[r] = np.copysign(np.pi / 2, np.sin(al[r]))
            al[1] = 0.0
            al[4] = -al[3]
            a_[3] = a_[4] = 0.0
            d_[4] = 0.0
        form = DHForm(
            d=_frozen(rows[0], (6,)),
            a=_frozen(rows[1], (6,)),
            alpha=_frozen(rows[2], (6,)),
            theta_offset=_frozen(rows[3], (6,)),
            sign=_frozen(sign, (6,)),
            base=_frozen(_frame(x[0], z[0], o[0]), (4, 4)),
            tool=_frozen(np.eye(4), (4, 4)),
            closed_form=opw,
            problem=problem,
            deviation_mm=0.0,
            deviation_rad=0.0,
            near_parallel=tuple(near),
        )
        # The tool: from the DH model's frame 6 to the chain's TCP, both at q = 0.
        tool = np.linalg.inv(form.fk(np.zeros(6), frames=True)[6]) @ self.fk(np.zeros(6))
        form = replace(form, tool=_frozen(tool, (4, 4)))
        return _with_deviation(self, form)


def _with_deviation(chain: KinematicChain, form: DHForm) -> DHForm:
    """``form`` with its deviation from ``chain``: frames whose joints turn about the same
    axes (DH frame ``i − 1`` ↔ joint ``i``'s frame, compared by origin distance to the axis
    line and axis direction) and the TCP."""
    dh = form.fk(_CHECK_Q, frames=True)
    ch = chain.fk(_CHECK_Q, frames=True)
    axis_ch = np.einsum("nkij,kj->nki", ch[:, 1:7, :3, :3], chain.axes)
    axis_dh = dh[:, :6, :3, 2] * form.sign[:, None]
    rel = ch[:, 1:7, :3, 3] - dh[:, :6, :3, 3]
    off_line = np.linalg.norm(rel - np.sum(rel * axis_dh, axis=-1)[..., None] * axis_dh, axis=-1)
    pos = max(float(np.max(off_line)), float(np.max(np.abs(dh[:, 7, :3, 3] - ch[:, 7, :3, 3]))))
    rot = max(
        float(np.max(np.abs(axis_ch - axis_dh))),
        float(np.max(np.abs(dh[:, 7, :3, :3] - ch[:, 7, :3, :3]))),
    )
    return replace(form, deviation_mm=pos, deviation_rad=rot)


def _frame(x: NDArray, z: NDArray, o: NDArray) -> NDArray:
    """The ``(4, 4)`` frame with axes ``x``, ``z × x``, ``z`` and origin ``o``."""
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, o
    return out


def _closest_params(p1: NDArray, u1: NDArray, p2: NDArray, u2: NDArray) -> tuple[float, float]:
    """Parameters ``(t, s)`` of the closest points ``p1 + t u1`` and ``p2 + s u2`` of two
    non-parallel lines with unit directions."""
    w0 = p1 - p2
    b, dd, e = u1 @ u2, u1 @ w0, u2 @ w0
    den = 1.0 - b * b
    return float((b * e - dd) / den), float((e - b * dd) / den)


def _closest(p1: NDArray, u1: NDArray, p2: NDArray, u2: NDArray) -> tuple[float, NDArray, NDArray]:
    """Distance of two non-parallel lines and their closest points (on line 1, on line 2)."""
    t, s = _closest_params(p1, u1, p2, u2)
    a, b = p1 + t * u1, p2 + s * u2
    return float(np.linalg.norm(b - a)), a, b


def _distance_to_line(point: NDArray, p: NDArray, u: NDArray) -> float:
    rel = point - p
    return float(np.linalg.norm(rel - (rel @ u) * u))
