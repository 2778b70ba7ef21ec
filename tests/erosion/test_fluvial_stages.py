"""Tests of the ``erosion.fluvial`` stage."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, Terrain
from landforge.core.errors import LayerError, ParameterError
from landforge.core.registry import get_stage
from landforge.noise import fbm

CS = 100.0


def _terrain(n: int = 32) -> Terrain:
    z = fbm((n, n), cell_size=CS, wavelength=n * CS / 2, octaves=5, seed=1) * 10 + 10
    return Terrain.empty((n, n), cell_size=CS).with_layers(elevation=z.astype(np.float32))


def test_registered() -> None:
    assert get_stage("erosion.fluvial").__name__ == "FluvialErosion"


@pytest.mark.parametrize("key", ["erodibility", "m", "uplift", "diffusivity", "dt", "n"])
def test_from_params_rejects_negative(key: str) -> None:
    with pytest.raises(ParameterError) as err:
        get_stage("erosion.fluvial").from_params({key: -1.0})
    assert err.value.key == key


def test_bad_layer_name() -> None:
    with pytest.raises(ParameterError) as err:
        get_stage("erosion.fluvial").from_params({"uplift_layer": "Bad Name"})
    assert err.value.key == "uplift_layer"


def test_writes_float32_and_does_not_mutate() -> None:
    t = _terrain()
    before = t["elevation"].copy()
    st = get_stage("erosion.fluvial").from_params({"duration": 2e5, "dt": 1e4, "diffusivity": 0.1})
    out = st.apply(t, Context.for_step(0, "f"))
    for name in ("elevation", "erosion_amount", "deposition_amount"):
        assert out[name].dtype == np.float32 and out[name].shape == t.shape
    assert np.array_equal(t["elevation"], before)
    assert not np.array_equal(out["elevation"], before)
    assert "erosion.fluvial: 20 steps" in out.history[-1]


def test_steps_ceil() -> None:
    st = get_stage("erosion.fluvial").from_params({"duration": 25.0, "dt": 10.0})
    assert st.steps() == 3


def test_layers_used_and_checked() -> None:
    t = _terrain()
    u = np.full(t.shape, 1e-3, np.float32)
    u[:, : t.shape[1] // 2] = 0
    t = t.with_layers(uplift=u)
    cls = get_stage("erosion.fluvial")
    st = cls.from_params({"uplift_layer": "uplift", "duration": 1e5})
    assert "uplift" in st.reads()
    out = st.apply(t, Context.for_step(0, "f"))
    left = (slice(1, -1), slice(1, t.shape[1] // 2 - 1))
    assert (out["elevation"][left] <= t["elevation"][left]).all()
    st2 = cls.from_params({"erodibility_layer": "hardness_k"})
    with pytest.raises(LayerError):
        st2.apply(t, Context.for_step(0, "f"))


def test_sea_boundary() -> None:
    t = _terrain()
    cls = get_stage("erosion.fluvial")
    st = cls.from_params({"boundary": "sea", "sea_level": 9.0, "duration": 1e5})
    out = st.apply(t, Context.for_step(0, "f"))
    sea = t["elevation"] <= 9.0
    assert (out["elevation"][sea] == t["elevation"][sea]).all()
