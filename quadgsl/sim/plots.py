"""Mission plots (PNG): the paper's Figures 15–18 (top-down trajectory on the concentration map),
Figure 19 (distance to the source over time) and Figure 21 (measured concentration over time).

Pure matplotlib (Agg backend) on plain arrays, so the plots can be redrawn from a saved mission log
(``mission.npz``) without MuJoCo. Frames: world x east, y north, metres, origin at the map's SW
corner; grids ``(ny, nx)`` with row = iy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadgsl.io import atomic_path


@dataclass(frozen=True)
class PlotStyle:
    """Figure look, shared by the three mission plots."""

    dpi: int = 110  # ~100 KB PNGs: small enough to ship a few under docs/
    width_in: float = 6.4  # matplotlib's default width; readable on a laptop screen
    conc_cmap: str = "viridis"  # perceptually uniform, readable in grey scale
    obstacle_rgba: tuple[float, float, float, float] = (0.25, 0.25, 0.25, 1.0)  # dark blocks
    path_color: str = "tab:red"  # trajectory: contrasts with viridis
    cell_color: str = "white"  # decision-cell markers on the dark map


def _figure(style: PlotStyle, aspect: float = 0.6):
    import matplotlib  # local: heavy optional plotting dependency

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt  # local: heavy optional plotting dependency

    fig, ax = plt.subplots(figsize=(style.width_in, style.width_in * aspect), dpi=style.dpi)
    return plt, fig, ax


def _save(plt, fig, path: str | Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return path


def _finish(plt, fig, ax, path: str | Path, ylabel: str, title: str) -> Path:
    """Common end of the time-series plots: axis labels, grid, title, save."""
    ax.set_xlabel("time since launch (s)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(plt, fig, path)


def plot_trajectory(
    path: str | Path,
    conc_map: np.ndarray,
    occupancy: np.ndarray,
    cell: float,
    trunk_xy: np.ndarray,
    cells: np.ndarray,
    source_xy: np.ndarray,
    title: str = "",
    style: PlotStyle = PlotStyle(),
    rough_region: tuple[float, float, float, float] | None = None,
) -> Path:
    """Top-down view: concentration map ``(ny, nx)`` ppm (log colour scale), dilated occupancy
    ``(ny, nx)`` bool in grey, the walked trunk path ``trunk_xy (N, 2)`` m, the visited decision
    cells ``cells (K, 2)`` as ``(iy, ix)``, the start (first cell) and the source ``(2,)`` m;
    ``rough_region = (x0, y0, x1, y1)`` m outlines the uneven ground."""
    ny, nx = occupancy.shape
    plt, fig, ax = _figure(style, aspect=ny / max(nx, 1) * 0.85)
    from matplotlib.colors import LogNorm  # local: heavy optional plotting dependency

    extent = (0.0, nx * cell, 0.0, ny * cell)
    c = np.asarray(conc_map, dtype=float)
    positive = c[c > 0]
    if positive.size:
        vmax = float(positive.max())
        vmin = max(float(np.percentile(positive, 5)), vmax * 1e-4)
        im = ax.imshow(
            np.clip(c, vmin, None),
            origin="lower",
            extent=extent,
            cmap=style.conc_cmap,
            norm=LogNorm(vmin=vmin, vmax=vmax),
            interpolation="nearest",
        )
        fig.colorbar(im, ax=ax, label="concentration above background (ppm)", shrink=0.85)
    occ_rgba = np.zeros((ny, nx, 4))
    occ_rgba[occupancy] = style.obstacle_rgba
    ax.imshow(occ_rgba, origin="lower", extent=extent, interpolation="nearest")
    if rough_region is not None:
        from matplotlib.patches import Rectangle  # local: optional plotting dependency

        x0, y0, x1, y1 = rough_region
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fill=False,
                ls="--",
                lw=1.2,
                ec="orange",
                label="rough ground",
            )
        )
    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    if len(cells):
        cx, cy = (cells[:, 1] + 0.5) * cell, (cells[:, 0] + 0.5) * cell
        ax.plot(cx, cy, "o", ms=3, color=style.cell_color, alpha=0.8, label="decision cells")
        ax.plot(cx[0], cy[0], "^", ms=10, color="magenta", mec="k", label="start")
    xy = np.asarray(trunk_xy, dtype=float).reshape(-1, 2)
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], "-", lw=1.6, color=style.path_color, label="trunk path")
    ax.plot(source_xy[0], source_xy[1], "*", ms=16, color="red", mec="k", label="source")
    ax.set_xlim(0, nx * cell)
    ax.set_ylim(0, ny * cell)
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.7)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(plt, fig, path)


def plot_distance(
    path: str | Path,
    times: np.ndarray,
    distance: np.ndarray,
    success_radius: float | None = None,
    title: str = "",
    style: PlotStyle = PlotStyle(),
) -> Path:
    """Distance (m) from the trunk to the source over mission time (s since launch): Figure 19.
    ``times (N,)``, ``distance (N,)``; ``success_radius`` draws the success distance as a dashed
    line."""
    plt, fig, ax = _figure(style, aspect=0.45)
    ax.plot(times, distance, "-", color="tab:blue", lw=1.5)
    if success_radius is not None:
        ax.axhline(success_radius, ls="--", color="grey", lw=1, label="success (adjacent cell)")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_ylim(bottom=0)
    return _finish(plt, fig, ax, path, "distance to source (m)", title)


def plot_concentration(
    path: str | Path,
    times: np.ndarray,
    readings: np.ndarray,
    decision_times: np.ndarray | None = None,
    decision_readings: np.ndarray | None = None,
    unit: str = "ppm",
    title: str = "",
    style: PlotStyle = PlotStyle(),
) -> Path:
    """Gas readings of the e-nose over mission time: Figure 21. ``times (S,)``, ``readings (S,)``
    (every sensor sample); ``decision_times/readings (K,)``: the value recorded for each cell."""
    plt, fig, ax = _figure(style, aspect=0.45)
    ax.plot(times, readings, "-", color="tab:green", lw=0.8, alpha=0.8, label="sensor samples")
    if decision_times is not None and decision_readings is not None and len(decision_times):
        ax.plot(decision_times, decision_readings, "o", ms=3, color="k", label="recorded per cell")
    ax.legend(loc="upper left", fontsize=8)
    # two lines: a long unit ("ppm above background") on one line is taller than the axes
    return _finish(plt, fig, ax, path, f"measured concentration\n({unit})", title)


def plot_contact_schedule(
    path: str | Path,
    times: np.ndarray,
    contacts: np.ndarray,
    legs: tuple[str, ...] = ("FL", "FR", "RL", "RR"),
    title: str = "",
    style: PlotStyle = PlotStyle(),
) -> Path:
    """The gait's contact schedule: one row per foot, a bar wherever it is in stance.
    ``times (N,)`` s (equally spaced log ticks), ``contacts (N, len(legs))`` bool."""
    t = np.asarray(times, dtype=float).reshape(-1)
    c = np.asarray(contacts, dtype=bool).reshape(len(t), -1)
    plt, fig, ax = _figure(style, aspect=0.35)
    half = 0.5 * float(np.median(np.diff(t))) if len(t) > 1 else 0.005
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    for j in range(len(legs)):
        edges = np.diff(np.concatenate([[0], c[:, j].astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        bars = [(t[a] - half, t[b] - t[a] + 2 * half) for a, b in zip(starts, ends)]
        row = len(legs) - 1 - j  # first leg on top
        ax.broken_barh(bars, (row - 0.35, 0.7), color=colors[j % len(colors)])
        duty = float(c[:, j].mean()) if len(c) else 0.0
        ax.text(1.005, (row + 0.5) / len(legs), f"{duty:.0%}", transform=ax.transAxes, va="center")
    ax.set_yticks(range(len(legs)), list(reversed(legs)))
    ax.set_ylim(-0.6, len(legs) - 0.4)
    if len(t):
        ax.set_xlim(t[0] - half, t[-1] + half)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("foot in stance")
    ax.grid(axis="x", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(plt, fig, path)
