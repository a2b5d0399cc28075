"""The kinematic refinement's acceleration residual: where the units are on the body, from what they feel.

A unit's accelerometer reads ``a_u = R_uᵀ (p̈_u + g ẑ)`` (``R_u`` its orientation,
``p_u`` its position, Z up).  The orientations cancel gravity between two units:
``R_u a_u - R_hip a_hip = p̈_u - p̈_hip``, and the hip unit sits on the root, so
this is the second derivative of the unit's position *relative to the root*,
which the bone rotations set (the shank unit's acceleration says how the thigh
swings; its orientation does not).  Over a lag of ``h`` frames the exact
discrete relation is::

    d(t) - 2 d(t-h) + d(t-2h) = Δt² Σ_k (h - |k - (t-h)|) · ä(k),   t-2h < k < t

with ``d = p_u - p_root`` and ``ä`` the measured relative accelerations (a
triangular window: ``h`` = 1 is the plain second difference, a longer lag
low-passes the measurement).  The residual holds the two earlier frames fixed
(causal) and leaves ``d(t)`` to the bone rotations:
``r_u = d_u(M) - 2 d_u(t-h) + d_u(t-2h) - D_u``, weighted by ``1 / (σ_a h² Δt²)²``
(``σ_a``: the expected error of the relative acceleration, m/s², taken as
correlated over the window, as the mounting and orientation errors are).  The
earlier frames are the refinement's own output (``anchor="output"``: the
residual can correct a lasting error, but its errors feed back, a double
integrator of the measurement's) or the blend before the refinement
(``"blend"``: no feedback; it corrects the blend's motion, not its offset).
Everything is kept in the world frame between frames and turned into the
frame's reference heading frame for the residual.  A world rotation ``ω`` of
bone ``k`` moves ``d_u`` by ``ω × (p_u - start_k)`` when ``k`` carries the unit.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from app.core.skeleton import Skeleton

_GRAVITY_FREE_UNIT = "hip"  # the unit on the root: the other units' accelerations are taken relative to it


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class AccelerationTerm:
    """The residual block of the module docstring for one skeleton and one set of units.

    Parameters
    ----------
    skeleton : Skeleton
        The output body (its lengths, metres, and rest axes).
    placements : PlacementSet
        The units' bone placements.
    names : sequence of str
        The units used, in input order; needs the ``hip`` unit on the root (else the term is inactive).
    chain : list of int
        The refiner's chain bones, parents first (every ancestor of the units' bones).
    parent_of : dict
        Parent of each chain bone but the root.
    noise : float
        ``σ_a``, m/s².
    lag : int
        ``h``, frames.
    rate : float
        Frames per second.
    anchor : {"output", "blend"}
        Which earlier frames the residual holds fixed (module docstring).
    """

    def __init__(self, skeleton: Skeleton, placements, names, chain, parent_of, noise: float, lag: int,
                 rate: float, anchor: str = "output"):
        from app.core.reconstruction.kinematic_refine import matrices

        by_name = {p.name: p for p in placements.sensors}
        names = list(names)
        self.hip = names.index(_GRAVITY_FREE_UNIT) if _GRAVITY_FREE_UNIT in names else None
        self.units = [u for u, n in enumerate(names) if u != self.hip]
        self.bones = [skeleton.index(by_name[names[u]].bone) for u in self.units]
        self.along = np.array([by_name[names[u]].along for u in self.units])
        self.chain, self.parent_of = chain, parent_of
        if any(b not in chain for b in self.bones):
            raise ValueError("every unit's bone must be on the refinement's chain")
        axes = matrices(np.asarray(skeleton.axes))
        offsets = skeleton.directions * skeleton.lengths[:, None]
        self.local_offset = {b: axes[b].T @ offsets[b] for b in chain}  # C_bᵀ · offset: in the bone's frame
        if anchor not in ("output", "blend"):
            raise ValueError(f"acceleration anchor {anchor!r}: use 'output' or 'blend'")
        if int(lag) < 1:
            raise ValueError(f"acceleration lag {lag}: needs at least 1 frame")
        self.noise, self.lag, self.dt, self.anchor = float(noise), int(lag), 1.0 / float(rate), anchor
        self.active = bool(self.hip is not None and self.units and np.isfinite(self.noise) and self.noise > 0)
        k = np.arange(1, 2 * self.lag)
        self.window = (self.lag - np.abs(k - self.lag)) * self.dt ** 2  # weights of ä(t-k), k = 1 .. 2h-1
        self.weight = 1.0 / (self.noise * self.lag ** 2 * self.dt ** 2) ** 2 if self.active else 0.0
        self._carries = None  # (U, n) whether each refiner column moves each unit, built on first use
        self.reset()

    def reset(self) -> None:
        """A new take (or a gap in the refined frames): the term waits for 2h frames again."""
        self._measured: deque = deque(maxlen=2 * self.lag)  # (U, 3) world relative accelerations, newest last
        self._positions: deque = deque(maxlen=2 * self.lag)  # (U, 3) world d_u of the refined frames
        self._target, self._yaw = None, 0.0

    def begin(self, acc: np.ndarray, quat_matrices: np.ndarray, yaw: float) -> None:
        """Take frame t's (S, 3) accelerations (m/s², unit frames) and (S, 3, 3) world orientations.

        ``yaw``: the frame's reference heading (the refinement's frame is ``R_z(-yaw)`` of the world).
        Sets the target of :meth:`block` when the history holds 2h frames.
        """
        self._target = None
        if not self.active:
            return
        world = np.einsum("sij,sj->si", quat_matrices, acc)
        ready = len(self._positions) == 2 * self.lag and len(self._measured) == 2 * self.lag
        if ready:
            measured = np.stack(self._measured)[::-1][: 2 * self.lag - 1]  # ä(t-1), ä(t-2), ...
            past = self._positions
            known = -2.0 * past[-self.lag] + past[-2 * self.lag] - np.einsum("k,kuc->uc", self.window, measured)
            self._target = known @ _yaw_matrix(yaw)  # rows: R_z(-yaw) · v, the refinement's frame
        self._measured.append(world[self.units] - world[self.hip])
        self._yaw = yaw

    def positions(self, o: dict) -> tuple[np.ndarray, dict]:
        """(U, 3) ``d_u`` of chain orientations ``o`` (3x3 each) and the chain bones' start points."""
        end, start = {0: np.zeros(3)}, {0: np.zeros(3)}
        for b in self.chain[1:]:
            start[b] = end[self.parent_of[b]]
            end[b] = start[b] + o[b] @ self.local_offset[b]
        d = np.stack([start[b] + a * (o[b] @ self.local_offset[b]) for b, a in zip(self.bones, self.along)])
        return d, start

    def block(self, o: dict, unknown: list, bone_of: np.ndarray, world_axes: np.ndarray):
        """The residual (3U,) and its Jacobian (3U, n) at chain orientations ``o``; None before 2h frames.

        ``unknown``: the refiner's unknown bones; ``bone_of`` (n,) each column's unknown; ``world_axes``
        (3, n) each column's world rotation axis.
        """
        if self._target is None:
            return None
        d, start = self.positions(o)
        resid = d + self._target
        if self._carries is None or self._carries.shape[1] != len(bone_of):
            self._carries = np.array([[k in self._ancestors(b) for k in unknown] for b in self.bones])[:, bone_of]
        carries = self._carries  # (U, n): column moves the unit
        lever = d[:, None, :] - np.stack([start[unknown[i]] for i in bone_of])[None]  # (U, n, 3)
        jac = np.cross(world_axes.T[None], lever) * carries[..., None]  # (U, n, 3)
        return resid.reshape(-1), np.swapaxes(jac, 1, 2).reshape(-1, len(bone_of))

    def _ancestors(self, b: int) -> set:
        """``b`` and every chain bone above it, the root included."""
        out = {0}
        while b > 0:
            out.add(b)
            b = self.parent_of[b]
        return out

    def end(self, refined: dict, blend: dict) -> None:
        """Record the frame's ``d_u`` (in the world frame) for the next frames: of the ``refined`` chain
        orientations or of the ``blend``'s (the anchor)."""
        if self.active:
            o = refined if self.anchor == "output" else blend
            self._positions.append(self.positions(o)[0] @ _yaw_matrix(self._yaw).T)
