"""The grid's ``mean`` noise draws (one draw per cell reading) against the body's per-sample
path (``samples``): the same mean and spread of readings, for the gas sensors and the wind."""

from __future__ import annotations

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.search.sensing import GridSensors, detection_threshold

MOVE_S = (2.5, 2.5 * np.sqrt(2))
WINDOW_S = 0.75
N = 40000


def readings(
    kind: str, draw: str, c0: float, c1: float, w: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Gas and wind readings of ``N`` sensors that started at ``c0`` ppm and moved (half of
    them diagonally) into a cell of ``c1`` ppm and wind ``w`` m/s."""
    s = GridSensors([kind], N, MOVE_S, WINDOW_S, np.random.default_rng(7), draw)
    idx, m = np.arange(N), np.zeros(N, dtype=np.int64)
    wind = np.tile(np.asarray(w, dtype=np.float64), (N, 1))
    s.sense(idx, m, np.full(N, c0), wind, None)
    return s.sense(idx, m, np.full(N, c1), wind, idx % 2)


@pytest.mark.parametrize(
    ("kind", "c0", "c1"),
    [
        ("pid", 0.0, 0.0),
        ("pid", 0.0, 0.03),
        ("pid", 2.0, 1.0),
        ("co2", 0.0, 0.0),
        ("co2", 0.0, 60.0),
        ("co2", 80.0, 5.0),
    ],
)
def test_mean_draws_match_the_per_sample_readings_in_mean_and_spread(
    kind: str, c0: float, c1: float
) -> None:
    (g_mean, _), (g_samp, _) = (readings(kind, d, c0, c1, (0.3, 0.1)) for d in ("mean", "samples"))
    sd = float(g_samp.std())
    # the mean to 4 standard errors, the spread to 3 %
    assert abs(float(g_mean.mean()) - float(g_samp.mean())) < 4 * sd / np.sqrt(N) + 1e-12
    assert float(g_mean.std()) == pytest.approx(sd, rel=0.03)
    assert (g_mean >= 0).all() or kind == "co2"


@pytest.mark.parametrize("w", [(0.5, 0.1), (-0.05, 0.02), (0.0, 0.0), (0.005, -0.004)])
def test_mean_wind_draws_match_the_per_sample_readings(w: tuple[float, float]) -> None:
    (_, w_mean), (_, w_samp) = (readings("pid", d, 0.0, 0.0, w) for d in ("mean", "samples"))
    assert w_mean.dtype == np.float32 and w_mean.shape == (N, 2)
    for axis in range(2):
        sd = float(w_samp[:, axis].std())
        assert abs(float(w_mean[:, axis].mean() - w_samp[:, axis].mean())) < 4 * sd / np.sqrt(N)
        assert float(w_mean[:, axis].std()) == pytest.approx(sd, rel=0.03)


def test_mox_draws_its_samples_either_way_and_the_draw_is_checked() -> None:
    (g_mean, _), (g_samp, _) = (
        readings("mox", d, 0.0, 5.0, (0.3, 0.0)) for d in ("mean", "samples")
    )
    assert float(g_mean.mean()) == pytest.approx(float(g_samp.mean()), rel=0.02)
    with pytest.raises(QuadgslError, match="noise draw"):
        GridSensors(["pid"], 1, MOVE_S, WINDOW_S, np.random.default_rng(0), "each")


def test_thresholds_are_those_of_the_per_sample_readings() -> None:
    for kind in ("pid", "co2"):
        g, _ = readings(kind, "samples", 0.0, 0.0, (0.0, 0.0))
        assert detection_threshold(kind) == pytest.approx(float(g.mean() + 3 * g.std()), rel=0.03)
