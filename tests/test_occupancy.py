import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.terrain.occupancy import occupancy_grid


def test_box_blocks_its_cells_and_dilation_grows_it():
    box = np.array([[7.5, 7.5, 1.0, 1.0, 0.0]])
    bare = occupancy_grid((15, 15), box, cell=0.5)
    assert bare.shape == (30, 30)
    assert bare.sum() == 4 and bare[14:16, 14:16].all()
    dilated = occupancy_grid((15, 15), box, cell=0.5, dilate_radius=0.2)
    assert dilated.sum() == 16 and (dilated >= bare).all()


def test_rotated_box_and_bad_sizes():
    box = np.array([[5.0, 5.0, 4.0, 0.2, np.pi / 2]])  # a thin wall along y after rotation
    g = occupancy_grid((10, 10), box, cell=0.5)
    assert g[:, 9].sum() == 8 and g[:, 10].sum() == 8 and g.sum() == 16
    with pytest.raises(QuadgslError):
        occupancy_grid((-1, 10), box)
    with pytest.raises(QuadgslError):
        occupancy_grid((10, 10), box, cell=0)
