"""Synthetic grid maps shared by the grid-environment tests."""

from __future__ import annotations

import pytest

from quadgsl.search.maps import GridMaps
from quadgsl.search.synthetic import synthetic_field


@pytest.fixture(scope="module")
def boxes() -> GridMaps:
    return GridMaps.from_field(synthetic_field("boxes", wind=(0.3, 0.1)))


@pytest.fixture(scope="module")
def empty() -> GridMaps:
    return GridMaps.from_field(synthetic_field("empty", wind=(-0.2, 0.25)))
