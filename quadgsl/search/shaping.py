"""Potential-based reward shaping for training (Ng, Harada & Russell 1999): a dense, training-only
signal that rewards moving towards the source, which the policy can only predict from what it
smells and feels.

The potential of a cell is ``Φ = −κ · d`` with ``d`` the number of decisions (8-connected moves
into free cells, the grid environment's move rule) from the cell to the goal region (the source
cell and its 8 neighbours, where an episode succeeds). A transition ``s → s'`` earns
``F = γ Φ(s') − Φ(s)`` on top of the environment's reward, with ``Φ = 0`` at the goal (success
ends the episode there). Shaping of this form leaves the optimal policy unchanged; it only makes
the gradient of the return visible at every step, which the sparse success reward does not.

Only training uses it (``DQNConfig.shaping = κ``, ``quadgsl train --shaping K``): the network
never sees the distance, evaluations and every benchmark use the environment's reward alone, and
``κ = 0`` (the default) gives the unshaped run bit for bit.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from quadgsl.search.maps import HEADING_OFFSETS_RC, transform_grid

_EIGHT = np.ones((3, 3), dtype=bool)


def goal_distance(occupancy: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """``(ny, nx)`` float32: decisions from every free cell to the goal region of ``source``
    (0 inside it); cells that cannot reach it (or are blocked) get the largest finite distance
    + 1, so that a potential stays bounded."""
    free = ~np.asarray(occupancy, dtype=bool)
    ny, nx = free.shape
    dist = np.full((ny, nx), -1, dtype=np.int64)
    front = np.zeros((ny, nx), dtype=bool)
    sy, sx = int(source[0]), int(source[1])
    front[max(sy - 1, 0) : sy + 2, max(sx - 1, 0) : sx + 2] = True
    front &= free
    d = 0
    while front.any():
        dist[front] = d
        d += 1
        grown = ndimage.binary_dilation(front, structure=_EIGHT)
        front = grown & free & (dist < 0)
    top = int(dist.max()) + 1 if (dist >= 0).any() else 1
    out: np.ndarray = np.where(dist >= 0, dist, top).astype(np.float32)
    return out


class Shaping:
    """The potentials of a map stack, per map and dihedral transform: ``dist (M, 8, S, S)``."""

    def __init__(self, occ: np.ndarray, sources: np.ndarray, kappa: float, gamma: float):
        self.kappa, self.gamma = float(kappa), float(gamma)
        base = [goal_distance(o, (int(s[0]), int(s[1]))) for o, s in zip(occ, sources)]
        self.dist = np.stack([np.stack([transform_grid(b, k) for k in range(8)]) for b in base])

    def bonus(
        self,
        map_id: np.ndarray,
        tf: np.ndarray,
        pos: np.ndarray,
        actions: np.ndarray,
        collision: np.ndarray,
        success: np.ndarray,
    ) -> np.ndarray:
        """``F (B,)`` of the moves ``actions`` taken from cells ``pos (B, 2)`` (before the step;
        a collision stays in place, a success ends at potential 0)."""
        new = np.where(collision[:, None], pos, pos + HEADING_OFFSETS_RC[actions])
        s = self.dist.shape[-1]
        new = np.clip(new, 0, s - 1)
        d0 = self.dist[map_id, tf, pos[:, 0], pos[:, 1]]
        d1 = np.where(success, 0.0, self.dist[map_id, tf, new[:, 0], new[:, 1]])
        out: np.ndarray = (self.kappa * (d0 - self.gamma * d1)).astype(np.float32)
        return out
