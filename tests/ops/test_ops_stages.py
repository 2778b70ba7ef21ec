"""Stage tests for landforge.ops: registration, layer contracts, validation, purity."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, LayerError, ParameterError, RasterDomain, Terrain, get_stage
from landforge.core.stage import Intent, Stage
from landforge.ops import stages as ops

OPS_IDS = [
    "ops.rescale",
    "ops.normalize",
    "ops.power",
    "ops.terrace",
    "ops.smooth",
    "ops.combine",
    "ops.mask.radial",
    "ops.mask.falloff",
    "ops.clamp",
    "ops.offset",
    "ops.scale",
]

RNG = np.random.default_rng(7)
SHAPE = (12, 10)
ELEV = (RNG.random(SHAPE, dtype=np.float32) * 500.0).astype(np.float32)
DETAIL = (RNG.random(SHAPE, dtype=np.float32) * 10.0 - 5.0).astype(np.float32)
MASK = RNG.random(SHAPE, dtype=np.float32)


def terrain(cell_size: float = 10.0) -> Terrain:
    return Terrain(
        RasterDomain(SHAPE, cell_size),
        {"elevation": ELEV.copy(), "detail": DETAIL.copy(), "mask": MASK.copy()},
    )


def ctx() -> Context:
    return Context.for_step(0, "step")


def run(stage: Stage, t: Terrain | None = None) -> Terrain:
    return stage.apply(terrain() if t is None else t, ctx())


# ---- contract over every ops stage ----------------------------------------------------


@pytest.mark.parametrize("stage_id", OPS_IDS)
def test_registered_and_constructs_from_defaults(stage_id: str) -> None:
    cls = get_stage(stage_id)
    assert cls.id == stage_id
    stage = cls.from_params({})
    assert stage == cls()
    assert cls.from_params(stage.to_params()) == stage
    assert cls.json_schema()["title"] == stage_id
    assert cls.doc_line()


@pytest.mark.parametrize("stage_id", OPS_IDS)
def test_writes_declared_layers_only_float32_no_mutation(stage_id: str) -> None:
    stage = get_stage(stage_id)()
    t = terrain()
    before = {k: t[k].copy() for k in t}
    out = stage.apply(t, ctx())
    for k in t:
        np.testing.assert_array_equal(t[k], before[k])
    changed = {k for k in out if k not in t or out[k] is not t[k]}
    assert changed <= set(stage.writes())
    for k in stage.writes():
        assert out[k].dtype == np.float32 and out[k].shape == SHAPE
        assert not out[k].flags.writeable
    assert set(stage.reads()) <= set(t)


@pytest.mark.parametrize("stage_id", OPS_IDS)
def test_deterministic(stage_id: str) -> None:
    stage = get_stage(stage_id)()
    a, b = run(stage), run(stage)
    for k in stage.writes():
        np.testing.assert_array_equal(a[k], b[k])


@pytest.mark.parametrize("stage_id", [s for s in OPS_IDS if s != "ops.combine"])
def test_layer_param_picks_layer(stage_id: str) -> None:
    cls = get_stage(stage_id)
    stage = cls.from_params({"layer": "detail"})
    assert stage.writes() == ("detail",)
    out = run(stage)
    np.testing.assert_array_equal(out["elevation"], ELEV)


@pytest.mark.parametrize("stage_id", OPS_IDS)
def test_bad_layer_name_is_parameter_error(stage_id: str) -> None:
    key = "a" if stage_id == "ops.combine" else "layer"
    with pytest.raises(ParameterError) as info:
        get_stage(stage_id).from_params({key: "Bad-Name"}, step="s1")
    assert info.value.key == key and info.value.step == "s1"
    assert "Bad-Name" in str(info.value)
    # constructed directly, the check runs in apply
    with pytest.raises(ParameterError):
        run(get_stage(stage_id)(**{key: "Bad-Name"}))


def test_missing_layer_is_layer_error() -> None:
    with pytest.raises(LayerError):
        run(ops.Rescale(layer="sediment"))


# ---- individual stages ----------------------------------------------------------------


def test_rescale_stage() -> None:
    out = run(ops.Rescale(min=-20.0, max=80.0))["elevation"]
    assert out.min() == -20.0 and out.max() == 80.0


@pytest.mark.parametrize(("lo", "hi"), [(1.0, 1.0), (5.0, -5.0)])
def test_rescale_min_not_below_max_is_parameter_error(lo: float, hi: float) -> None:
    with pytest.raises(ParameterError, match="max") as info:
        ops.Rescale.from_params({"min": lo, "max": hi})
    assert info.value.key == "max"
    with pytest.raises(ParameterError):
        run(ops.Rescale(min=lo, max=hi))


def test_bounds_and_types_are_validated() -> None:
    with pytest.raises(ParameterError, match="exponent"):
        ops.Power.from_params({"exponent": 0.0})
    with pytest.raises(ParameterError, match="sharpness"):
        ops.Terrace.from_params({"sharpness": 1.5})
    with pytest.raises(ParameterError, match="step"):
        ops.Terrace.from_params({"step": 0.0})
    with pytest.raises(ParameterError, match="sigma"):
        ops.Smooth.from_params({"sigma": -1.0})
    with pytest.raises(ParameterError, match="method"):
        ops.Smooth.from_params({"method": "median"})
    with pytest.raises(ParameterError, match="mode"):
        ops.Combine.from_params({"mode": "divide"})
    with pytest.raises(ParameterError, match="center"):
        ops.RadialMask.from_params({"center": [0.5, 1.5]})
    with pytest.raises(ParameterError, match="width"):
        ops.EdgeFalloffMask.from_params({"width": 0.0})
    with pytest.raises(ParameterError, match="min"):
        ops.Clamp.from_params({"min": "0"})
    with pytest.raises(ParameterError, match="unknown parameter"):
        ops.Rescale.from_params({"minimum": 0.0})
    with pytest.raises(ParameterError, match="max"):
        ops.Clamp.from_params({"min": 2.0, "max": 1.0})
    assert ops.Clamp.from_params({"min": 1.0, "max": 1.0}).max == 1.0


def test_enum_params_from_strings() -> None:
    s = ops.Smooth.from_params({"method": "box", "mode": "wrap", "size": 30.0})
    assert s.method is ops.SmoothMethod.BOX and s.mode is ops.BoundaryMode.WRAP
    assert s.to_params()["method"] == "box"
    r = ops.RadialMask.from_params({"center": [0.25, 1]})
    assert r.center == (0.25, 1.0)


def test_normalize_stage() -> None:
    out = run(ops.Normalize())["elevation"]
    assert out.min() == 0.0 and out.max() == 1.0


def test_power_stage_identity() -> None:
    np.testing.assert_array_equal(run(ops.Power(exponent=1.0))["elevation"], ELEV)


def test_terrace_stage() -> None:
    np.testing.assert_array_equal(run(ops.Terrace(sharpness=0.0))["elevation"], ELEV)
    out = run(ops.Terrace(step=40.0, sharpness=1.0, offset=5.0))["elevation"]
    k = (out.astype(np.float64) - 5.0) / 40.0
    np.testing.assert_allclose(k, np.round(k), atol=1e-5)


def test_smooth_stage_honours_world_units() -> None:
    """sigma in metres: 2x cell size with the same sigma = half the sigma in cells."""
    coarse = ops.Smooth(sigma=40.0).apply(terrain(cell_size=20.0), ctx())["elevation"]
    fine = ops.Smooth(sigma=20.0).apply(terrain(cell_size=10.0), ctx())["elevation"]
    np.testing.assert_array_equal(coarse, fine)
    other = ops.Smooth(sigma=40.0).apply(terrain(cell_size=10.0), ctx())["elevation"]
    assert not np.array_equal(coarse, other)


def test_smooth_stage_tiny_sigma_is_identity_and_box() -> None:
    np.testing.assert_array_equal(run(ops.Smooth(sigma=4.0))["elevation"], ELEV)
    box = run(ops.Smooth(method="box", size=30.0, mode="wrap"))["elevation"]
    assert abs(float(box.mean(dtype=np.float64)) - float(ELEV.mean(dtype=np.float64))) < 1e-3


@pytest.mark.parametrize("mode", ["add", "subtract", "multiply", "min", "max"])
def test_combine_stage_modes(mode: str) -> None:
    ref = {
        "add": lambda a, b: 2 * a + 0.5 * b,
        "subtract": lambda a, b: 2 * a - 0.5 * b,
        "multiply": lambda a, b: (2 * a) * (0.5 * b),
        "min": lambda a, b: np.minimum(2 * a, 0.5 * b),
        "max": lambda a, b: np.maximum(2 * a, 0.5 * b),
    }[mode]
    stage = ops.Combine.from_params({"mode": mode, "weight_a": 2.0, "weight_b": 0.5})
    out = run(stage)["elevation"]
    np.testing.assert_allclose(
        out, ref(ELEV.astype(np.float64), DETAIL.astype(np.float64)), rtol=1e-6, atol=1e-3
    )


def test_combine_stage_lerp_at_mask_zero_and_one() -> None:
    t = terrain()
    zero = t.with_layers(mask=np.zeros(SHAPE, np.float32))
    one = t.with_layers(mask=np.ones(SHAPE, np.float32))
    stage = ops.Combine(mode=ops.CombineMode.LERP, out="blend")
    np.testing.assert_array_equal(stage.apply(zero, ctx())["blend"], ELEV)
    np.testing.assert_array_equal(stage.apply(one, ctx())["blend"], DETAIL)
    assert stage.writes() == ("blend",)
    assert set(stage.reads()) == {"elevation", "detail", "mask"}


def test_combine_layer_uses() -> None:
    uses = {u.name: u.intent for u in ops.Combine().layer_uses()}
    assert uses == {"elevation": Intent.READWRITE, "detail": Intent.READ}
    uses = {u.name: u.intent for u in ops.Combine(out="sum").layer_uses()}
    assert uses == {"elevation": Intent.READ, "detail": Intent.READ, "sum": Intent.WRITE}
    uses = {u.name: u.intent for u in ops.Combine(out="detail", mode="lerp").layer_uses()}
    assert uses == {"elevation": Intent.READ, "detail": Intent.READWRITE, "mask": Intent.READ}
    same = ops.Combine(a="elevation", b="elevation", mode="max").layer_uses()
    assert [(u.name, u.intent) for u in same] == [("elevation", Intent.READWRITE)]


def test_combine_missing_mask_is_layer_error() -> None:
    t = terrain().without_layers("mask")
    with pytest.raises(LayerError):
        ops.Combine(mode="lerp").apply(t, ctx())
    # the mask is not needed for other modes
    ops.Combine(mode="add").apply(t, ctx())


def test_radial_mask_stage() -> None:
    t = Terrain(RasterDomain((21, 21), 5.0))
    m = ops.RadialMask(radius=0.5, curve="linear").apply(t, ctx())["mask"]
    assert m[10, 10] == 1.0 and m[0, 0] == 0.0 and m[10, 0] == 0.0
    assert m.min() >= 0.0 and m.max() <= 1.0


def test_radial_mask_same_at_any_resolution() -> None:
    lo = ops.RadialMask(center=(0.3, 0.6)).apply(Terrain(RasterDomain((20, 20), 40.0)), ctx())
    hi = ops.RadialMask(center=(0.3, 0.6)).apply(Terrain(RasterDomain((80, 80), 10.0)), ctx())
    blocks = hi["mask"].reshape(20, 4, 20, 4).mean(axis=(1, 3))
    assert np.abs(blocks - lo["mask"]).max() < 0.05


@pytest.mark.parametrize("shape", ["square", "round"])
def test_falloff_stage(shape: str) -> None:
    t = Terrain(RasterDomain((31, 31), 10.0))
    m = ops.EdgeFalloffMask(width=60.0, shape=shape).apply(t, ctx())["mask"]
    assert np.all(m[0] == 0) and np.all(m[:, -1] == 0)
    assert m[15, 15] == 1.0


def test_clamp_offset_scale_stages() -> None:
    out = run(ops.Clamp(min=100.0, max=200.0))["elevation"]
    assert out.min() >= 100.0 and out.max() <= 200.0
    np.testing.assert_array_equal(run(ops.Offset(amount=3.0))["elevation"], ELEV + np.float32(3))
    np.testing.assert_allclose(run(ops.Scale(factor=0.5))["elevation"], ELEV * 0.5, rtol=1e-6)
