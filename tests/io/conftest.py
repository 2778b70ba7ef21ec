"""Shared fixtures of the io tests."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import RasterDomain, Terrain


def smooth_surface(n: int = 512, seed: int = 0, beta: float = 3.0) -> np.ndarray:
    """A smooth 1/f^beta random surface in metres, float32, range about 0..2000."""
    rng = np.random.default_rng(seed)
    kx = np.fft.fftfreq(n)[None, :]
    ky = np.fft.fftfreq(n)[:, None]
    k = np.hypot(kx, ky)
    k[0, 0] = 1.0
    amp = k ** (-(beta + 1) / 2)
    amp[0, 0] = 0.0
    spec = (rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n))) * amp
    z = np.real(np.fft.ifft2(spec))
    z = (z - z.min()) / (z.max() - z.min())
    return (z * 2000.0 - 150.0).astype(np.float32)


@pytest.fixture(scope="session")
def surface() -> np.ndarray:
    return smooth_surface()


@pytest.fixture
def terrain() -> Terrain:
    rng = np.random.default_rng(3)
    shape = (40, 56)
    return Terrain(
        RasterDomain(shape, 12.5, (100.0, -50.0)),
        {
            "elevation": smooth_surface(56, seed=1)[:40],
            "moisture": rng.random(shape, dtype=np.float32),
            "sediment": np.zeros(shape, np.float32),
        },
        {"sea_level": 0.0, "name": "test"},
        ("noise.fbm(octaves=6)", "erosion.thermal(iterations=10)"),
    )
