"""Tendon geometry from an MJCF file (MuJoCo's XML format).

MuJoCo compiles the file (defaults, angle units, frames: everything its parser handles), after
:mod:`~forcedist.models.mjcf_source` has cleaned and bounded it (MuJoCo opens no file; actuators,
sensors, meshes ... are left out); forcedist then writes the compiled kinematic tree as symbolic
tendon lengths h(q), once against :class:`~forcedist.backend.Ops`, so CasADi and JAX both get
P(q) = dh/dq and the derivative term of (7.1) by automatic differentiation
(:class:`~forcedist.model.LengthCoupling`), as for the built-in thumb. The kinematics are
MuJoCo's ``mj_kinematics`` for hinge joints:

    x_b = x_parent + R_parent p_b,   R_b = R_parent R(quat_b)       (body frame, at q = ref)
    per hinge j of body b, in order:  anchor = x_b + R_b a_j,  R_b <- R_b Rot(axis_j, q_j - ref_j),
                                      x_b <- anchor - R_b a_j
    site s on body b:                 x_s = x_b + R_b p_s

Tendons:

- fixed (``<fixed>``): h_i = sum_j coef_ij q_j, a constant coupling P = [coef_ij];
- spatial (``<spatial>``): MuJoCo's ``mj_tendon``: h_i = sum of |x_{s_k+1} - x_{s_k}| over
  consecutive sites, and for each site - geom - site the path around the sphere or cylinder,
  with or without a side site (:mod:`forcedist.models.wrapping`); after a ``<pulley>`` each
  branch's pieces are divided by its divisor.

These are MuJoCo's ``ten_length``, and P(q) its tendon Jacobian (tests check both to 1e-9 and
d2h/dq2 against differences of the Jacobian). Refused, with an error naming the element, rather
than approximated: ball, slide and free joints, a side site inside its geom (MuJoCo's inside
wrap) or one whose distance from the geom's centre changes with q, unnamed joints or tendons
(MuJoCo itself refuses wrapping geoms other than spheres and cylinders).
Joints that the model does not list are held at their reference position.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Expr, Ops
from forcedist.errors import FieldError
from forcedist.model import ConstantCoupling, Coupling, LengthCoupling, length_blocks
from forcedist.models.mjcf_source import MjcfSource, check_compiled, clean_mjcf, compile_mjcf
from forcedist.models.wrapping import wrapped_length
from forcedist.validate import is_name

Scalar = float | Expr
Vec = tuple[Scalar, Scalar, Scalar]
Mat = tuple[Vec, Vec, Vec]


@dataclass(frozen=True)
class MjcfHand:
    """What a model takes from an MJCF file: names, the coupling, the reference joint
    position (MuJoCo's ``qpos0``), the joint ranges (NaN where a joint is unlimited) and what
    was left out of the compile ("3 actuators")."""

    path: Path
    joints: tuple[str, ...]
    tendons: tuple[str, ...]
    coupling: Coupling
    q_ref: np.ndarray
    q_range: np.ndarray  # n x 2
    ignored: tuple[str, ...] = ()


def compiled(
    path: Path, src: str = "<mjcf>", field: str = "mjcf", folder: Path | None = None
) -> tuple[Any, MjcfSource]:
    """MuJoCo's ``MjModel`` of ``path``, cleaned, bounded and checked (:mod:`.mjcf_source`: MuJoCo
    opens no file), and the cleaned source (what was ignored): the one compilation of a
    model's file, for its geometry here and for the closed loop's plant. Every problem is a
    :class:`FieldError` on ``field``."""
    import mujoco

    source = clean_mjcf(path, field, src, folder)
    mj = compile_mjcf(source, mujoco, path.name, field, src)
    check_compiled(mj, mujoco, field, src)
    return mj, source


def load_mjcf(
    path: Path,
    joints: tuple[str, ...] | None = None,
    tendons: tuple[str, ...] | None = None,
    src: str = "<mjcf>",
    field: str = "mjcf",
    folder: Path | None = None,
) -> MjcfHand:
    """Clean ``path`` and compile it with MuJoCo, and read its hinge joints and tendons.
    ``joints`` and ``tendons`` choose and order them (default: every hinge joint and every
    tendon, in file order); files it includes must be inside ``folder`` (default: its own).
    Every problem is a :class:`FieldError` on ``field``."""
    import mujoco

    mj, source = compiled(path, src, field, folder)
    geometry = _Geometry(mj, mujoco, src, field)
    all_joints = geometry.joint_names
    all_tendons = geometry.tendon_names
    joints = all_joints if joints is None else joints
    tendons = all_tendons if tendons is None else tendons
    for kind, chosen, known in (("joint", joints, all_joints), ("tendon", tendons, all_tendons)):
        unknown = [c for c in chosen if c not in known]
        if unknown:
            raise FieldError(
                f"{kind}s", f"{kind} {unknown[0]!r} is not in {path.name} ({', '.join(known)})", src
            )
    geometry.select(joints, tendons)
    return MjcfHand(
        path=path,
        joints=tuple(joints),
        tendons=tuple(tendons),
        coupling=geometry.coupling(),
        q_ref=geometry.q_ref,
        q_range=geometry.q_range,
        ignored=source.ignored,
    )


class _Geometry:
    """The compiled tree of one MjModel and the symbolic lengths of the chosen tendons."""

    def __init__(self, mj, mujoco, src: str, field: str) -> None:
        self.mj, self.mujoco, self.src, self.field = mj, mujoco, src, field
        enum = mujoco.mjtObj

        def name(kind, i: int, what: str) -> str:
            text = mujoco.mj_id2name(mj, kind, i)
            if not text:
                raise FieldError(field, f"{what} number {i} has no name (name every {what})", src)
            if not is_name(text):
                raise FieldError(
                    field,
                    f"{what} name {text!r}: use 1-64 letters, digits, _ . -, starting with a "
                    "letter or digit, no '..'",
                    src,
                )
            return text

        hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
        kinds = {
            int(v): k.removeprefix("mjJNT_").lower() for k, v in mujoco.mjtJoint.__members__.items()
        }
        for j in range(mj.njnt):
            if int(mj.jnt_type[j]) != hinge:
                label = mujoco.mj_id2name(mj, enum.mjOBJ_JOINT, j) or f"number {j}"
                raise FieldError(
                    field,
                    f"joint {label!r} is a {kinds[int(mj.jnt_type[j])]} joint: only hinge joints "
                    "are supported",
                    src,
                )
        self.joint_names = tuple(name(enum.mjOBJ_JOINT, j, "joint") for j in range(mj.njnt))
        self.tendon_names = tuple(name(enum.mjOBJ_TENDON, t, "tendon") for t in range(mj.ntendon))
        if not self.tendon_names:
            raise FieldError(field, "the MJCF file has no tendons", src)
        wrap = mujoco.mjtWrap
        self.SITE, self.JOINT = int(wrap.mjWRAP_SITE), int(wrap.mjWRAP_JOINT)
        self.PULLEY, self.CYLINDER = int(wrap.mjWRAP_PULLEY), int(wrap.mjWRAP_CYLINDER)
        self.GEOMS = (int(wrap.mjWRAP_SPHERE), self.CYLINDER)
        self.q_ref = np.array([mj.qpos0[mj.jnt_qposadr[j]] for j in range(mj.njnt)])
        self.q_range = np.where(
            np.asarray(mj.jnt_limited, bool)[:, None], np.asarray(mj.jnt_range, float), np.nan
        )

    def _check_side_site(self, tendon: str, w: int) -> None:
        """Refuse a side site that is, or may come, inside its wrapping geom: there MuJoCo
        wraps by ``wrap_inside``, which :mod:`forcedist.models.wrapping` does not implement. A
        side site at a fixed distance from the geom's centre (on the geom's body, or moved only
        by rotations about it) is checked once; one that moves relative to it is refused."""
        mj, mujoco = self.mj, self.mujoco
        enum = mujoco.mjtObj
        side, geom = round(float(mj.wrap_prm[w])), int(mj.wrap_objid[w])
        if side < 0:
            return
        q = ca.SX.sym("q", mj.njnt)
        frames = self._frames(CASADI, {j: q[j] for j in range(mj.njnt)})
        centre, _ = self._geom_frame(frames, geom)
        gap = _sub3(self._site(frames, side), centre)
        square = ca.SX(_dot(gap, gap))
        distance = ca.Function("side", [q], [square, ca.gradient(square, q)])
        low = np.where(np.isnan(self.q_range[:, 0]), self.q_ref - 1.0, self.q_range[:, 0])
        high = np.where(np.isnan(self.q_range[:, 1]), self.q_ref + 1.0, self.q_range[:, 1])
        postures = [self.q_ref, *np.random.default_rng(0).uniform(low, high, (8, mj.njnt))]
        values = [[np.asarray(v, float).ravel() for v in distance(p)] for p in postures]
        names = (
            mujoco.mj_id2name(mj, enum.mjOBJ_SITE, side) or f"number {side}",
            mujoco.mj_id2name(mj, enum.mjOBJ_GEOM, geom) or f"number {geom}",
        )
        where = f"tendon {tendon!r}: side site {names[0]!r} of geom {names[1]!r}"
        if max(float(np.abs(slope).max(initial=0.0)) for _, slope in values) > 1e-12:
            raise FieldError(
                self.field,
                f"{where} moves relative to the geom: only a side site at a fixed distance from "
                "the geom's centre is supported",
                self.src,
            )
        if values[0][0][0] < float(mj.geom_size[geom][0]) ** 2:
            raise FieldError(
                self.field,
                f"{where} is inside the geom (MuJoCo's inside wrap is not supported)",
                self.src,
            )

    def _wraps(self, t: int) -> range:
        start = int(self.mj.tendon_adr[t])
        return range(start, start + int(self.mj.tendon_num[t]))

    def select(self, joints: tuple[str, ...], tendons: tuple[str, ...]) -> None:
        """Choose the joints and tendons; a tendon the model does not use is not checked."""
        self.joint_index = [self.joint_names.index(j) for j in joints]
        self.tendon_index = [self.tendon_names.index(t) for t in tendons]
        for t in self.tendon_index:
            for w in self._wraps(t):
                if int(self.mj.wrap_type[w]) in self.GEOMS:
                    self._check_side_site(self.tendon_names[t], w)
        self.q_ref = self.q_ref[self.joint_index]
        self.q_range = self.q_range[self.joint_index]

    def coupling(self) -> Coupling:
        fixed = all(
            int(self.mj.wrap_type[w]) == self.JOINT
            for t in self.tendon_index
            for w in self._wraps(t)
        )
        if fixed:
            P = np.zeros((len(self.tendon_index), len(self.joint_index)))
            for i, t in enumerate(self.tendon_index):
                for w in self._wraps(t):
                    j = int(self.mj.wrap_objid[w])
                    if j in self.joint_index:
                        P[i, self.joint_index.index(j)] += float(self.mj.wrap_prm[w])
            return ConstantCoupling(P)
        return LengthCoupling(
            self.lengths, block_structure=length_blocks(self.lengths, len(self.joint_index))
        )

    # -- the symbolic kinematics ---------------------------------------------------------------

    def lengths(self, ops: Ops, q: Expr) -> Expr:
        """h(q) of the chosen tendons (m), MuJoCo's ``ten_length``."""
        mj = self.mj
        angle: dict[int, Scalar] = {
            j: float(self.mj.qpos0[mj.jnt_qposadr[j]]) for j in range(mj.njnt)
        }
        for k, j in enumerate(self.joint_index):
            angle[j] = q[k]
        path = _Paths(self, ops, self._frames(ops, angle))
        out = []
        for t in self.tendon_index:
            total: Scalar = 0.0
            wraps = list(self._wraps(t))
            if int(mj.wrap_type[wraps[0]]) == self.JOINT:
                for w in wraps:
                    total = _add(total, _mul(float(mj.wrap_prm[w]), angle[int(mj.wrap_objid[w])]))
            else:
                total = self._spatial_length(path, wraps)
            out.append(total if not isinstance(total, float) else ops.const(total))
        return ops.stack(out)

    def _frames(self, ops: Ops, angle: dict[int, Scalar]) -> list[tuple[Vec, Mat]]:
        mj = self.mj
        frames: list[tuple[Vec, Mat]] = [((0.0, 0.0, 0.0), _EYE)]
        for b in range(1, mj.nbody):
            x_p, R_p = frames[int(mj.body_parentid[b])]
            x = _add3(x_p, _matvec(R_p, _const3(mj.body_pos[b])))
            R = _matmul(R_p, _quat_matrix(mj.body_quat[b]))
            start = int(mj.body_jntadr[b])
            for j in range(start, start + int(mj.body_jntnum[b])) if start >= 0 else ():
                a = _const3(mj.jnt_pos[j])
                anchor = _add3(x, _matvec(R, a))
                theta = _sub(angle[j], float(mj.qpos0[mj.jnt_qposadr[j]]))
                R = _matmul(R, _axis_rotation(ops, _const3(mj.jnt_axis[j]), theta))
                x = _sub3(anchor, _matvec(R, a))
            frames.append((x, R))
        return frames

    def _spatial_length(self, path: _Paths, wraps: list[int]) -> Scalar:
        """MuJoCo's ``mj_tendon`` on one spatial tendon: straight segments between consecutive
        sites, a site - geom - site piece around each wrapping geom, and after a pulley each
        piece divided by the pulley's divisor (a pulley separates branches: no segment joins the
        sites on either side of it)."""
        mj = self.mj
        kind = [int(mj.wrap_type[w]) for w in wraps]
        obj = [int(mj.wrap_objid[w]) for w in wraps]
        total: Scalar = 0.0
        divisor, j = 1.0, 0
        while j < len(wraps) - 1:
            if self.PULLEY in (kind[j], kind[j + 1]):
                if kind[j] == self.PULLEY:
                    divisor = float(mj.wrap_prm[wraps[j]])
                j += 1
                continue
            if kind[j + 1] in self.GEOMS:
                side = round(float(mj.wrap_prm[wraps[j + 1]]))
                piece = path.piece(obj[j], obj[j + 2], obj[j + 1], side)
                j += 2
            else:
                piece = path.piece(obj[j], obj[j + 1])
                j += 1
            total = _add(total, _mul(1.0 / divisor, piece))
        return total

    def _geom_frame(self, frames: list[tuple[Vec, Mat]], g: int) -> tuple[Vec, Mat]:
        x, R = frames[int(self.mj.geom_bodyid[g])]
        centre = _add3(x, _matvec(R, _const3(self.mj.geom_pos[g])))
        return centre, _matmul(R, _quat_matrix(self.mj.geom_quat[g]))

    def _site(self, frames: list[tuple[Vec, Mat]], s: int) -> Vec:
        x, R = frames[int(self.mj.site_bodyid[s])]
        return _add3(x, _matvec(R, _const3(self.mj.site_pos[s])))


class _Paths:
    """The pieces of tendon paths at one q, each built once however many tendons share it (the
    graph, and so the generated C, holds it once): site positions, geom frames, sites in a
    geom's frame, and straight or wrapped pieces between two sites."""

    def __init__(self, geometry: _Geometry, ops: Ops, frames: list[tuple[Vec, Mat]]) -> None:
        self.mj, self.ops, self.frames = geometry.mj, ops, frames
        self.cylinder = {
            int(self.mj.wrap_objid[w]): int(self.mj.wrap_type[w]) == geometry.CYLINDER
            for w in range(self.mj.nwrap)
            if int(self.mj.wrap_type[w]) in geometry.GEOMS
        }
        self.site = functools.cache(lambda s: geometry._site(frames, s))
        self.geom = functools.cache(lambda g: geometry._geom_frame(frames, g))
        self.local = functools.cache(self._local)
        self.piece = functools.cache(self._piece)

    def _local(self, g: int, s: int) -> Vec:
        """Site s in the frame of geom g."""
        centre, R = self.geom(g)
        return _matTvec(R, _sub3(self.site(s), centre))

    def _piece(self, s0: int, s1: int, geom: int = -1, side: int = -1) -> Scalar:
        """The path from site s0 to site s1: straight, or around ``geom`` (its side site
        ``side``, -1 for none) as :func:`wrapped_length`."""
        if geom < 0:
            gap = _sub3(self.site(s1), self.site(s0))
            return self.ops.sqrt(_dot(gap, gap))
        return wrapped_length(
            self.ops,
            self.local(geom, s0),
            self.local(geom, s1),
            float(self.mj.geom_size[geom][0]),
            self.cylinder[geom],
            self.local(geom, side) if side >= 0 else None,
        )


# -- 3-vectors and 3x3 matrices of scalars, folding the constant zeros and ones --------------


def _is(v: Scalar, c: float) -> bool:
    return isinstance(v, float) and v == c


def _add(a: Scalar, b: Scalar) -> Scalar:
    return b if _is(a, 0.0) else a if _is(b, 0.0) else a + b


def _sub(a: Scalar, b: Scalar) -> Scalar:
    return a if _is(b, 0.0) else a - b


def _mul(a: Scalar, b: Scalar) -> Scalar:
    if _is(a, 0.0) or _is(b, 0.0):
        return 0.0
    return b if _is(a, 1.0) else a if _is(b, 1.0) else a * b


def _const3(v) -> Vec:
    return (float(v[0]), float(v[1]), float(v[2]))


def _add3(a: Vec, b: Vec) -> Vec:
    return (_add(a[0], b[0]), _add(a[1], b[1]), _add(a[2], b[2]))


def _sub3(a: Vec, b: Vec) -> Vec:
    return (_sub(a[0], b[0]), _sub(a[1], b[1]), _sub(a[2], b[2]))


def _dot(a: Vec, b: Vec) -> Scalar:
    return _add(_add(_mul(a[0], b[0]), _mul(a[1], b[1])), _mul(a[2], b[2]))


def _matvec(R: Mat, v: Vec) -> Vec:
    return (_dot(R[0], v), _dot(R[1], v), _dot(R[2], v))


def _matTvec(R: Mat, v: Vec) -> Vec:
    return tuple(_dot((R[0][k], R[1][k], R[2][k]), v) for k in range(3))  # type: ignore[return-value]


def _matmul(A: Mat, B: Mat) -> Mat:
    cols = [(B[0][k], B[1][k], B[2][k]) for k in range(3)]
    return tuple(tuple(_dot(A[i], cols[k]) for k in range(3)) for i in range(3))  # type: ignore[return-value]


_EYE: Mat = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _quat_matrix(quat) -> Mat:
    """The rotation of a unit quaternion (w, x, y, z), as MuJoCo's ``mju_quat2Mat``."""
    w, x, y, z = (float(c) for c in quat)
    if (w, x, y, z) == (1.0, 0.0, 0.0, 0.0):
        return _EYE
    return (
        (w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z),
    )


def _axis_rotation(ops: Ops, axis: Vec, theta: Scalar) -> Mat:
    """Rot(axis, theta) = I + sin(theta) [axis]x + (1 - cos(theta)) [axis]x^2 (Rodrigues)."""
    s, c = ops.sin(theta), ops.cos(theta)
    v = _sub(1.0, c)
    ax, ay, az = axis

    def entry(i: int, k: int) -> Scalar:
        outer = _mul(v, axis[i] * axis[k] - (1.0 if i == k else 0.0))
        cross = {(0, 1): -az, (1, 0): az, (0, 2): ay, (2, 0): -ay, (1, 2): -ax, (2, 1): ax}
        return _add(_add(1.0 if i == k else 0.0, outer), _mul(cross.get((i, k), 0.0), s))

    return tuple(tuple(entry(i, k) for k in range(3)) for i in range(3))  # type: ignore[return-value]


__all__ = [
    "Mat",
    "MjcfHand",
    "Scalar",
    "Vec",
    "compiled",
    "load_mjcf",
]
