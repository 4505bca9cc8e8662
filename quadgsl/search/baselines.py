"""Classical gas-source-search baselines on the navigation grid, one object per robot.

They get the same information as the DQN: the occupancy grid (known map), and at each decision the
robot's cell with the concentration (ppm) and wind (m/s, ``(x, y)`` in the grid frame) measured
there. ``reset(occupancy (ny, nx) bool, rng, cell=0.5)`` starts an episode;
``act(cell (iy, ix), concentration, wind (2,)) -> heading`` (0 = east, counter-clockwise in 45°
steps). Every baseline picks only free headings (the known map): a wanted heading that is blocked
becomes the free heading closest to it in angle.

- ``random``: a uniformly random free heading each step.
- ``gradient``: gradient climbing on the measured concentrations: move to the neighbour with the
  highest measured concentration when it beats the current cell; in the plume with no better
  measured neighbour, probe an unmeasured neighbour; otherwise explore (persistent random walk).
- ``surge-cast`` (Lochmatter & Martinoli): in the plume (concentration > threshold, wind > 0.1
  m/s) surge upwind; on losing it cast crosswind 1 m to one side then 2 m to the other, twice;
  then explore.
- ``surge-spiral``: surge as above; on losing the plume walk an outward square spiral (first leg
  1 m, legs growing 0.4 m every 2 legs) until the plume is found again.
- ``infotaxis`` (Vergassola et al. 2007): a posterior over the source cell from hit / no-hit
  detections with the 2-D hit rate ``μ = R · exp(s·V / 2D) · K0(d/λ) / ln(λ/a)`` (``s`` the
  downwind offset of the sensor from the candidate, advection along the mean measured wind at
  speed ``V`` (the measured one, or ``BaselineParams.wind_speed``), ``λ = √(Dτ / (1 +
  V²τ/4D))``), moving to the neighbour with the largest expected entropy
  decrease; cells next to visited cells are excluded (reaching them would have ended the search).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.special import k0

from quadgsl import QuadgslError
from quadgsl.search.maps import HEADING_OFFSETS_RC, free_headings

#: a grid cell ``(iy, ix)``.
Cell = tuple[int, int]

_ANGLES = np.arange(8) * (math.pi / 4)


def heading_toward(vx: float, vy: float) -> int:
    """The heading index closest to the direction ``(vx, vy)``."""
    return int(round(math.atan2(vy, vx) / (math.pi / 4))) % 8


@dataclass(frozen=True)
class BaselineParams:
    """Shared constants of the classical baselines."""

    #: plume detection threshold (ppm): well above sensor noise, well below GADEN's ~10 ppm core.
    threshold: float = 0.2
    #: wind below this speed (m/s) gives no usable direction (Lochmatter's 0.1 m/s).
    wind_min: float = 0.1
    #: probability of a new random heading per exploration step (persistent random walk).
    turn_prob: float = 0.2
    #: surge-cast: cast leg (m) to the first side; the second side is twice as long.
    cast_m: float = 1.0
    #: surge-cast: failed casts before falling back to exploration.
    max_casts: int = 2
    #: surge-spiral: first spiral leg (m) and its growth every two legs (m).
    spiral_m: float = 1.0
    spiral_growth_m: float = 0.4
    #: infotaxis: turbulent diffusivity (m²/s), particle lifetime (s), sensor radius (m) and
    #: emission rate (hits/s). D = 0.2 m²/s: with 0.05 m²/s the plume model is so narrow that
    #: the posterior collapses on empty15.
    diffusivity: float = 0.2
    lifetime: float = 100.0
    sensor_radius: float = 0.25
    emission: float = 1.0
    #: infotaxis: one detection window per decision (s), the travel time of one cell.
    sample_s: float = 2.5
    #: infotaxis: the wind speed (m/s) of the plume model; None: the speed of the mean measured
    #: wind (the model's wind direction is always the measured one).
    wind_speed: float | None = None


class GridBaseline:
    """Common state: the occupancy, visit counts and the obstacle-aware heading choice."""

    name: ClassVar[str] = "base"
    #: Allowed moves ``(ny, nx, 8)`` of a clearance navigation grid (None: all between free cells);
    #: set after ``reset``.
    moves: np.ndarray | None = None

    def __init__(self, params: BaselineParams = BaselineParams()) -> None:
        self.p = params

    def reset(self, occupancy: np.ndarray, rng: np.random.Generator, cell: float = 0.5) -> None:
        self.occ = np.asarray(occupancy, dtype=bool)
        self.rng = rng
        self.cell = float(cell)
        self.visits = np.zeros(self.occ.shape, dtype=np.int32)
        self.heading = int(rng.integers(0, 8))
        self.moves = None

    def free_headings(self, cell: Cell) -> np.ndarray:
        """``(8,)`` bool: the headings whose next cell is inside the map and free (and an allowed
        move)."""
        return free_headings(self.occ, cell, self.moves)

    def closest_free(self, cell: Cell, want: int) -> int:
        """The free heading closest in angle to ``want`` (ties broken at random)."""
        ok = self.free_headings(cell)
        if not ok.any():
            return want
        diff = np.abs((np.arange(8) - want + 4) % 8 - 4).astype(float)
        diff[~ok] = np.inf
        best = np.flatnonzero(diff == diff.min())
        return int(self.rng.choice(best))

    def explore(self, cell: Cell) -> int:
        """Persistent random walk preferring less visited neighbours."""
        ok = self.free_headings(cell)
        if ok[self.heading] and self.rng.random() > self.p.turn_prob:
            return self.heading
        cand = np.flatnonzero(ok)
        if cand.size == 0:
            return self.heading
        n = np.asarray(cell)[None, :] + HEADING_OFFSETS_RC[cand]
        v = self.visits[n[:, 0], n[:, 1]]
        cand = cand[v == v.min()]
        self.heading = int(self.rng.choice(cand))
        return self.heading

    def observe(self, cell: Cell, concentration: float, wind: np.ndarray) -> None:
        """Record a measurement at ``cell`` (counts the visit)."""
        self.visits[cell[0], cell[1]] += 1

    def act(self, cell: Cell, concentration: float, wind: np.ndarray) -> int:  # pragma: no cover
        """The next heading from the measurement at ``cell``."""
        raise NotImplementedError


class RandomWalk(GridBaseline):
    name: ClassVar[str] = "random"

    def act(self, cell: Cell, concentration: float, wind: np.ndarray) -> int:
        self.observe(cell, concentration, wind)
        ok = np.flatnonzero(self.free_headings(cell))
        return int(self.rng.choice(ok)) if ok.size else 0


class GradientClimb(GridBaseline):
    name: ClassVar[str] = "gradient"

    def reset(self, occupancy: np.ndarray, rng: np.random.Generator, cell: float = 0.5) -> None:
        super().reset(occupancy, rng, cell)
        self.conc = np.full(self.occ.shape, np.nan)

    def act(self, cell: Cell, concentration: float, wind: np.ndarray) -> int:
        self.observe(cell, concentration, wind)
        self.conc[cell[0], cell[1]] = concentration
        ok = self.free_headings(cell)
        cand = np.flatnonzero(ok)
        if cand.size == 0:
            return 0
        n = np.asarray(cell)[None, :] + HEADING_OFFSETS_RC[cand]
        vals = self.conc[n[:, 0], n[:, 1]]
        measured = ~np.isnan(vals)
        if measured.any() and np.nanmax(vals) > concentration:
            self.heading = int(cand[measured][np.argmax(vals[measured])])
            return self.heading
        if concentration > self.p.threshold and (~measured).any():
            unm = cand[~measured]
            self.heading = int(self.rng.choice(unm))
            return self.heading
        return self.explore(cell)


class SurgeCast(GridBaseline):
    name: ClassVar[str] = "surge-cast"

    def reset(self, occupancy: np.ndarray, rng: np.random.Generator, cell: float = 0.5) -> None:
        super().reset(occupancy, rng, cell)
        self.mode = "explore"
        self.plan: list[int] = []
        self.casts = 0
        self.upwind: int | None = None

    def in_plume(self, concentration: float, wind: np.ndarray) -> bool:
        return concentration > self.p.threshold and float(np.hypot(*wind)) > self.p.wind_min

    def lost_plume(self, cell: Cell) -> int:
        """Cast: crosswind ``cast_m`` to one side, then twice that to the other."""
        if self.upwind is None or self.casts >= self.p.max_casts:
            self.mode = "explore"
            return self.explore(cell)
        self.casts += 1
        side = 1 if self.rng.random() < 0.5 else -1
        cross1 = (self.upwind + 2 * side) % 8
        cross2 = (self.upwind - 2 * side) % 8
        n1 = max(1, round(self.p.cast_m / self.cell))
        self.plan = [cross1] * n1 + [cross2] * (2 * n1)
        self.mode = "cast"
        return self.follow_plan(cell)

    def follow_plan(self, cell: Cell) -> int:
        want = self.plan.pop(0)
        if not self.free_headings(cell)[want]:
            self.plan = []
        return self.closest_free(cell, want)

    def act(self, cell: Cell, concentration: float, wind: np.ndarray) -> int:
        self.observe(cell, concentration, wind)
        if self.in_plume(concentration, wind):
            self.mode, self.casts = "surge", 0
            self.upwind = heading_toward(-wind[0], -wind[1])
            self.heading = self.closest_free(cell, self.upwind)
            return self.heading
        if self.mode == "cast" and self.plan:
            return self.follow_plan(cell)
        if self.mode in ("surge", "cast"):
            return self.lost_plume(cell)
        return self.explore(cell)


class SurgeSpiral(SurgeCast):
    name: ClassVar[str] = "surge-spiral"

    def lost_plume(self, cell: Cell) -> int:
        start = self.upwind if self.upwind is not None else self.heading
        legs = []
        h = (start + 2) % 8  # first leg crosswind
        for leg in range(40):
            length_m = self.p.spiral_m + self.p.spiral_growth_m * (leg // 2)
            legs += [h] * max(1, round(length_m / self.cell))
            h = (h + 2) % 8
        self.plan = legs
        self.mode = "cast"
        return self.follow_plan(cell)

    def follow_plan(self, cell: Cell) -> int:
        want = self.plan.pop(0)
        if not self.free_headings(cell)[want]:
            # blocked: skip the rest of this leg (turn early)
            while self.plan and self.plan[0] == want:
                self.plan.pop(0)
        if not self.plan:
            self.mode = "explore"
        return self.closest_free(cell, want)


class Infotaxis(GridBaseline):
    name: ClassVar[str] = "infotaxis"

    def reset(self, occupancy: np.ndarray, rng: np.random.Generator, cell: float = 0.5) -> None:
        super().reset(occupancy, rng, cell)
        self.post = (~self.occ).astype(float)
        self.post /= self.post.sum()
        self.wind_sum = np.zeros(2)
        self.n_wind = 0
        ny, nx = self.occ.shape
        dy, dx = np.mgrid[-(ny - 1) : ny, -(nx - 1) : nx]
        # sensor − source (m), (2ny-1, 2nx-1, 2)
        self.disp = np.stack([dx, dy], axis=-1) * self.cell
        self._table_wind: np.ndarray | None = None
        self._table = np.zeros(0)

    def hit_table(self) -> np.ndarray:
        """P(hit) for every sensor − source displacement, ``(2ny − 1, 2nx − 1)``."""
        p = self.p
        w = self.wind_sum / max(1, self.n_wind)
        if self._table_wind is not None and np.allclose(w, self._table_wind, atol=0.02):
            return self._table
        measured = float(np.hypot(*w))
        e = w / measured if measured > 1e-6 else np.zeros(2)
        speed = measured if p.wind_speed is None else p.wind_speed
        lam = math.sqrt(
            p.diffusivity * p.lifetime / (1 + speed**2 * p.lifetime / (4 * p.diffusivity))
        )
        d = np.maximum(np.hypot(self.disp[..., 0], self.disp[..., 1]), p.sensor_radius)
        s = self.disp @ e
        log_mu = s * speed / (2 * p.diffusivity) + np.log(k0(d / lam) + 1e-300)
        mu = (
            p.emission
            / math.log(max(lam / p.sensor_radius, 1.01))
            * np.exp(np.minimum(log_mu, 50.0))
        )
        self._table = 1.0 - np.exp(-mu * p.sample_s)
        self._table = np.clip(self._table, 1e-6, 1 - 1e-6)
        self._table_wind = w.copy()
        return self._table

    def likelihood(self, cell: Cell) -> np.ndarray:
        """P(hit at ``cell`` | source at each cell) ``(ny, nx)``."""
        ny, nx = self.occ.shape
        y0, x0 = (ny - 1) - cell[0], (nx - 1) - cell[1]
        lik: np.ndarray = self.hit_table()[::-1, ::-1][y0 : y0 + ny, x0 : x0 + nx]
        return lik

    @staticmethod
    def _entropy(p: np.ndarray) -> float:
        q = p[p > 0]
        return float(-(q * np.log(q)).sum())

    def _exclude_near(self, post: np.ndarray, cell: Cell) -> np.ndarray:
        out: np.ndarray = post.copy()
        out[max(0, cell[0] - 1) : cell[0] + 2, max(0, cell[1] - 1) : cell[1] + 2] = 0.0
        return out

    def act(self, cell: Cell, concentration: float, wind: np.ndarray) -> int:
        self.observe(cell, concentration, wind)
        if float(np.hypot(*wind)) > 1e-9:
            self.wind_sum += wind
            self.n_wind += 1
        hit = concentration > self.p.threshold
        lik = self.likelihood(cell)
        self.post *= lik if hit else (1.0 - lik)
        self.post = self._exclude_near(self.post, cell)
        tot = self.post.sum()
        if tot <= 0 or not np.isfinite(tot):  # model contradicted: restart from the map prior
            self.post = (~self.occ).astype(float)
            self.post = self._exclude_near(self.post, cell)
            tot = self.post.sum()
        self.post /= tot
        ok = self.free_headings(cell)
        best, best_h = np.inf, None
        for h in np.flatnonzero(ok):
            n = (int(cell[0] + HEADING_OFFSETS_RC[h, 0]), int(cell[1] + HEADING_OFFSETS_RC[h, 1]))
            rest = self._exclude_near(self.post, n)
            p_found = 1.0 - rest.sum()
            s_exp = 0.0
            if rest.sum() > 0:
                ln = self.likelihood(n)
                ph = float((rest * ln).sum() / rest.sum())
                hit_post = rest * ln
                miss_post = rest * (1 - ln)
                s_hit = self._entropy(hit_post / hit_post.sum()) if hit_post.sum() > 0 else 0.0
                s_miss = self._entropy(miss_post / miss_post.sum()) if miss_post.sum() > 0 else 0.0
                s_exp = (1 - p_found) * (ph * s_hit + (1 - ph) * s_miss)
            # tie-break toward less visited cells
            s_exp += 1e-6 * self.visits[n]
            if s_exp < best:
                best, best_h = s_exp, int(h)
        if best_h is None:
            return 0
        self.heading = best_h
        return best_h


BASELINES: dict[str, type[GridBaseline]] = {
    cls.name: cls for cls in (RandomWalk, GradientClimb, SurgeCast, SurgeSpiral, Infotaxis)
}


def make_baseline(
    name: str,
    params: BaselineParams = BaselineParams(),
) -> GridBaseline:
    """A baseline by name (``random | gradient | surge-cast | surge-spiral | infotaxis``)."""
    try:
        return BASELINES[name](params)
    except KeyError:
        raise QuadgslError(
            f"unknown baseline {name!r}; choose from {', '.join(BASELINES)}"
        ) from None
