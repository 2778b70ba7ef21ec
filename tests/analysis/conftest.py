import numpy as np
import pytest


@pytest.fixture(scope="session")
def jacksboro():
    """The Jacksboro fault DEM shipped with matplotlib, on square ~83.5 m cells."""
    cbook = pytest.importorskip("matplotlib.cbook")
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(data["elevation"], dtype=np.float32)
    lat = np.radians(0.5 * (float(data["ymin"]) + float(data["ymax"])))
    dx = float(data["dx"]) * 111320.0 * np.cos(lat)
    dy = float(data["dy"]) * 110950.0
    return z, 0.5 * (dx + dy)
