"""Shortest paths on the navigation grid: A* (8-connected, diagonal cost √2, in cells).

Moves follow the grid environment's rule: a step may go to any of the 8 neighbours that is inside
the map and free (no corner-cutting check, as in the environment), and, given a clearance grid's
``moves (ny, nx, 8)`` bool (headings 0 east, counter-clockwise in 45° steps;
:func:`quadgsl.terrain.navgrid.navigation_grid`), is an allowed move. Costs are in cells;
multiply by the cell size for metres.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable

import numpy as np
from scipy import ndimage

from quadgsl import QuadgslError
from quadgsl.terrain.navgrid import STEPS

SQRT2 = math.sqrt(2.0)
#: ``(dy, dx, cost, heading)`` of the 8 steps (heading: index into the navigation grid's moves).
_NEIGHBOURS = [
    (dy, dx, SQRT2 if dx and dy else 1.0, STEPS.index((dx, dy)))
    for dy in (-1, 0, 1)
    for dx in (-1, 0, 1)
    if dx or dy
]


def octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    """Octile distance between cells ``(iy, ix)``: the exact 8-connected distance without
    obstacles."""
    dy, dx = abs(a[0] - b[0]), abs(a[1] - b[1])
    return (SQRT2 - 1.0) * min(dx, dy) + max(dx, dy)


def astar(
    occupancy: np.ndarray,
    start: tuple[int, int],
    goals: Iterable[tuple[int, int]],
    moves: np.ndarray | None = None,
) -> float:
    """Length (cells) of the shortest 8-connected path from ``start`` to any cell in ``goals``.

    ``occupancy (ny, nx)`` bool (True blocked); ``goals``: iterable of ``(iy, ix)``; ``moves``:
    optional allowed moves (module docstring). Returns ``inf`` when no goal is reachable. The
    octile heuristic to the nearest goal is admissible and consistent, so the first goal popped is
    optimal."""
    return _search(occupancy, start, goals, moves)[0]


def astar_path(
    occupancy: np.ndarray,
    start: tuple[int, int],
    goals: Iterable[tuple[int, int]],
    moves: np.ndarray | None = None,
) -> list[int]:
    """The headings (0..7, module docstring) of a shortest path from ``start`` to a goal (as
    :func:`astar`); a :class:`QuadgslError` when no goal is reachable."""
    _, goal, parent = _search(occupancy, start, goals, moves)
    if goal is None:
        raise QuadgslError(f"A*: no goal is reachable from {tuple(start)}")
    headings: list[int] = []
    c = goal
    while c in parent:
        c, k = parent[c]
        headings.append(k)
    return headings[::-1]


def _search(
    occupancy: np.ndarray,
    start: tuple[int, int],
    goals: Iterable[tuple[int, int]],
    moves: np.ndarray | None,
) -> tuple[float, tuple[int, int] | None, dict[tuple[int, int], tuple[tuple[int, int], int]]]:
    """A*: ``(cost, goal reached or None, parent: cell -> (previous cell, heading))``."""
    occ = np.asarray(occupancy, dtype=bool)
    ny, nx = occ.shape
    goal_set = {(int(g[0]), int(g[1])) for g in goals}
    if not goal_set:
        raise QuadgslError("A*: empty goal set")
    start = (int(start[0]), int(start[1]))
    if not (0 <= start[0] < ny and 0 <= start[1] < nx) or occ[start]:
        raise QuadgslError(f"A*: start cell {start} is blocked or outside the {ny}x{nx} map")
    goal_list = list(goal_set)

    def h(c: tuple[int, int]) -> float:
        return min(octile(c, g) for g in goal_list)

    best = {start: 0.0}
    parent: dict[tuple[int, int], tuple[tuple[int, int], int]] = {}
    heap = [(h(start), 0.0, start)]
    while heap:
        _, g, c = heapq.heappop(heap)
        if c in goal_set:
            return g, c, parent
        if g > best.get(c, math.inf):
            continue
        for dy, dx, w, k in _NEIGHBOURS:
            n = (c[0] + dy, c[1] + dx)
            if moves is not None and not moves[c[0], c[1], k]:
                continue
            if 0 <= n[0] < ny and 0 <= n[1] < nx and not occ[n]:
                ng = g + w
                if ng < best.get(n, math.inf) - 1e-12:
                    best[n] = ng
                    parent[n] = (c, k)
                    heapq.heappush(heap, (ng + h(n), ng, n))
    return math.inf, None, parent


def goal_cells(occupancy: np.ndarray, source_cell: tuple[int, int]) -> list[tuple[int, int]]:
    """The success region: the free cells at or adjacent (8-neighbourhood) to the source."""
    ny, nx = occupancy.shape
    sy, sx = source_cell
    return [
        (y, x)
        for y in range(sy - 1, sy + 2)
        for x in range(sx - 1, sx + 2)
        if 0 <= y < ny and 0 <= x < nx and not occupancy[y, x]
    ]


def reachable_mask(
    occupancy: np.ndarray, cell: tuple[int, int], moves: np.ndarray | None = None
) -> np.ndarray:
    """``(ny, nx)`` bool: free cells 8-connected to ``cell`` (the cell itself counts as free);
    with ``moves``, the cells ``cell`` reaches by allowed moves or is reached from."""
    free = ~np.asarray(occupancy, dtype=bool)
    free[cell] = True
    if moves is None:
        labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=int))
        mask: np.ndarray = labels == labels[cell]
        return mask
    ny, nx = free.shape
    mask = np.zeros_like(free)
    mask[cell] = True
    todo = [(int(cell[0]), int(cell[1]))]
    while todo:
        c = todo.pop()
        for dy, dx, _, k in _NEIGHBOURS:
            n = (c[0] + dy, c[1] + dx)
            back = STEPS.index((-dx, -dy))
            if not (0 <= n[0] < ny and 0 <= n[1] < nx) or mask[n] or not free[n]:
                continue
            if moves[c[0], c[1], k] or moves[n[0], n[1], back]:
                mask[n] = True
                todo.append(n)
    return mask
