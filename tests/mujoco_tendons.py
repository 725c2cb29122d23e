"""MuJoCo's own tendon geometry at a posture: the reference the MJCF tests compare against."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np


class MuJoCo:
    """MuJoCo's tendon lengths, dense tendon Jacobian and wrap state at a posture."""

    def __init__(self, path: Path | None = None, xml: str | None = None) -> None:
        self.m = (
            mujoco.MjModel.from_xml_path(str(path))
            if xml is None
            else mujoco.MjModel.from_xml_string(xml)
        )
        self.d = mujoco.MjData(self.m)

    def at(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, d = self.m, self.d
        d.qpos[:] = q
        mujoco.mj_fwdPosition(m, d)
        J = np.zeros((m.ntendon, m.nv))
        mujoco.mju_sparse2dense(J, d.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind)
        return np.array(d.ten_length), J

    def state(self, q: np.ndarray) -> tuple[int, ...]:
        """The objects on every tendon's path (a geom id where it wraps, -1 for sites)."""
        self.at(q)
        d = self.d
        path = np.asarray(d.wrap_obj).ravel()
        return tuple(
            int(o)
            for a, n in zip(d.ten_wrapadr, d.ten_wrapnum, strict=True)
            for o in path[a : a + n]
        )

    def hessian(self, q: np.ndarray, step: float) -> np.ndarray:
        """d2h/dq2 (tendon x joint x joint) by central differences of the Jacobian."""
        cols = []
        for k in range(len(q)):
            e = np.zeros(len(q))
            e[k] = step
            cols.append((self.at(q + e)[1] - self.at(q - e)[1]) / (2 * step))
        return np.stack(cols, axis=2)
