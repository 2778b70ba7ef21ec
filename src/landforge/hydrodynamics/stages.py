"""Stages ``hydro.euler``, ``hydro.shallow_water``, ``hydro.burgers`` and ``hydro.kdv``.

The paper's pipeline (seed 000): a fractal base heightmap, then hydrodynamic layers in a
user-chosen order. The three *layer* stages (Euler, Burgers, KdV) solve their equation,
write the result as a height contribution in metres to their own layer (``output``) and
blend it into ``elevation`` (:mod:`landforge.hydrodynamics.blend`); the shallow-water
stage erodes ``elevation`` itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Annotated

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError
from landforge.core.layers import check_layer_param
from landforge.core.registry import register_stage
from landforge.core.stage import Context, Intent, LayerUse, Param, Stage
from landforge.core.terrain import Terrain
from landforge.hydrodynamics.blend import BlendMode, blend_heights
from landforge.hydrodynamics.burgers import burgers_layer
from landforge.hydrodynamics.euler import (
    EulerBoundary,
    simulate_euler,
    velocity_along,
    velocity_from_stream,
)
from landforge.hydrodynamics.kdv import kdv_layer, soliton_train
from landforge.hydrodynamics.shallow_water import simulate_shallow_water
from landforge.noise import fbm
from landforge.ops.filters import smooth_gaussian

__all__ = [
    "BurgersLayer",
    "EulerInterpretation",
    "EulerLayer",
    "EulerVelocity",
    "KdVInit",
    "KdVLayer",
    "ShallowWater",
    "WaterBoundary",
]

Azimuth = Annotated[
    float,
    Param("Direction the 1-D waves run toward, clockwise from north.", unit="deg", ge=0, lt=360),
]
BlendParam = Annotated[
    BlendMode, Param("How the contribution joins elevation: add, multiply, max, overlay, lerp.")
]
Weight = Annotated[
    float, Param("Weight of the contribution in the blend.", unit="1", ge=-100, le=100)
]
MaskParam = Annotated[str, Param("Blend weight layer of lerp, 0..1 (empty = 1 everywhere).")]


def _check_name(key: str, name: str, *, empty: bool) -> None:
    check_layer_param(key, name, optional=empty)


def _noise(
    terrain: Terrain, ctx: Context, wavelength: float, octaves: int = 6
) -> NDArray[np.float32]:
    d = terrain.domain
    return fbm(
        d.shape,
        cell_size=d.cell_size,
        origin=d.origin,
        wavelength=wavelength,
        octaves=octaves,
        seed=ctx.kernel_seed(),
    )


class _HydroLayer(Stage):
    """Shared parameters and blending of the layer stages."""

    uses = (LayerUse("elevation", Intent.READWRITE, "Heights, with the contribution blended in."),)

    def _names(self) -> dict[str, tuple[str, bool]]:
        """Layer-name parameters: key -> (value, may be empty)."""
        return {"output": (self.output, False), "mask": (self.mask, True)}  # type: ignore[attr-defined]

    def check(self) -> None:
        """Reject layer names that are not snake_case."""
        for key, (name, empty) in self._names().items():
            _check_name(key, name, empty=empty)
        if self.output == "elevation":  # type: ignore[attr-defined]
            raise ParameterError("must not be 'elevation' (the blend target)", key="output")

    def _reads(self) -> tuple[LayerUse, ...]:
        return ()

    def layer_uses(self) -> tuple[LayerUse, ...]:
        """Elevation, the contribution layer, and the mask or source layers named."""
        uses = [
            *type(self).uses,
            LayerUse(self.output, Intent.WRITE, "The layer's height contribution, m."),  # type: ignore[attr-defined]
            *self._reads(),
        ]
        blend = BlendMode(self.blend)  # type: ignore[attr-defined]
        if blend is BlendMode.LERP and self.mask:  # type: ignore[attr-defined]
            uses.append(LayerUse(self.mask, Intent.READ, "Blend weight, 0..1."))  # type: ignore[attr-defined]
        return tuple(uses)

    def _blend(self, terrain: Terrain, c: NDArray[np.float32], height: float) -> Terrain:
        mode = BlendMode(self.blend)  # type: ignore[attr-defined]
        mask = None
        if mode is BlendMode.LERP and self.mask:  # type: ignore[attr-defined]
            mask = terrain.named(self.mask, "mask")  # type: ignore[attr-defined]
        z = blend_heights(
            terrain["elevation"],
            c,
            mode=mode,
            weight=self.weight,  # type: ignore[attr-defined]
            height=height,
            mask=mask,
        )
        return terrain.with_layers(elevation=z, **{self.output: c.astype(np.float32)})  # type: ignore[attr-defined]


# ---- Euler -------------------------------------------------------------------------------


class EulerVelocity(StrEnum):
    """Where the initial velocity of ``hydro.euler`` comes from."""

    NOISE = "noise"
    GRADIENT = "gradient"


class EulerInterpretation(StrEnum):
    """What of the final flow becomes heights."""

    DENSITY = "density"
    VELOCITY = "velocity"


@register_stage("hydro.euler")
@dataclass(frozen=True, kw_only=True)
class EulerLayer(_HydroLayer):
    """2-D incompressible Euler flow; the advected particle density becomes heights.

    Wraps :func:`~landforge.hydrodynamics.euler.simulate_euler` (the paper's eq. 1). The
    initial velocity is divergence-free, from a stream function: fBm of
    ``vortex_wavelength`` (``velocity = "noise"``) or the elevation smoothed by a Gaussian of
    ``vortex_wavelength / 2 pi`` (``"gradient"``: the flow runs along the terrain's
    contours, round its hills and hollows), scaled so
    the fastest cell moves at ``speed``. A passive density of "selected particles" starts
    as fBm of ``density_wavelength`` mapped to [0, 1], or as the ``density_layer`` clipped
    to [0, 1] (a mask, for example from ``ops.normalize``), and is carried by the flow for
    ``time`` seconds; the flow winds it into swirls, filaments and fronts. The contribution
    is ``height * density`` (the paper's choice) or, with ``interpretation = "velocity"``,
    ``height * (u . d) / speed`` for the unit vector ``d`` at ``azimuth``.

    Examples
    --------
    >>> import numpy as np
    >>> from landforge.core import Context, Terrain
    >>> t = Terrain.empty((32, 32), 50.0).with_layers(elevation=np.zeros((32, 32), np.float32))
    >>> out = EulerLayer(time=300.0, vortex_wavelength=500.0).apply(t, Context.for_step(0, "e"))
    >>> bool(0 <= out["euler_layer"].min() and out["euler_layer"].max() <= 200)
    True
    """

    time: Annotated[float, Param("Simulated time.", unit="s", ge=0, le=1e9)] = 2000.0
    speed: Annotated[float, Param("Fastest initial flow speed.", unit="m/s", gt=0, le=1e4)] = 1.0
    velocity: Annotated[
        EulerVelocity, Param("Initial velocity: noise vortices, or along the contours.")
    ] = EulerVelocity.NOISE
    vortex_wavelength: Annotated[
        float, Param("Wavelength of the initial vortices (noise velocity).", unit="m", gt=0)
    ] = 2000.0
    density_layer: Annotated[
        str, Param("Layer of the initial density, clipped to 0..1 (empty = fBm).")
    ] = ""
    density_wavelength: Annotated[
        float, Param("Wavelength of the fBm initial density.", unit="m", gt=0)
    ] = 1500.0
    interpretation: Annotated[
        EulerInterpretation, Param("Heights from the final density, or from the velocity.")
    ] = EulerInterpretation.DENSITY
    azimuth: Annotated[
        float,
        Param("Direction d of the velocity interpretation, from north.", unit="deg", ge=0, lt=360),
    ] = 90.0
    boundary: Annotated[
        EulerBoundary, Param("periodic, or walls (free slip, no flow through the edges).")
    ] = EulerBoundary.WALLS
    cfl: Annotated[float, Param("Courant number of the time step.", unit="1", gt=0, le=1)] = 0.5
    height: Annotated[float, Param("Height of density 1.", unit="m", gt=0, le=1e5)] = 200.0
    output: Annotated[str, Param("Layer the contribution is written to.")] = "euler_layer"
    blend: BlendParam = BlendMode.ADD
    weight: Weight = 1.0
    mask: MaskParam = ""

    def _names(self) -> dict[str, tuple[str, bool]]:
        return {**super()._names(), "density_layer": (self.density_layer, True)}

    def _reads(self) -> tuple[LayerUse, ...]:
        if self.density_layer:
            return (LayerUse(self.density_layer, Intent.READ, "Initial density, 0..1."),)
        return ()

    def apply(self, terrain: Terrain, ctx: Context) -> Terrain:
        """Return the terrain with the Euler contribution written and blended."""
        self.check()
        cs = terrain.domain.cell_size
        if EulerVelocity(self.velocity) is EulerVelocity.NOISE:
            psi = _noise(terrain, ctx, self.vortex_wavelength, octaves=3).astype(np.float64)
        else:
            # the contours of the terrain at the vortices' scale, not its every wrinkle
            sigma = self.vortex_wavelength / (2 * np.pi)
            psi = smooth_gaussian(terrain["elevation"], sigma=sigma, cell_size=cs)
            psi = psi.astype(np.float64)
        # mirrored at the edges whatever the boundary (noise does not wrap, so a periodic
        # stream function would put a jet along the seam); simulate_euler then projects it
        u, v = velocity_from_stream(psi, cell_size=cs, boundary=EulerBoundary.WALLS)
        peak = float(np.sqrt(np.max(u.astype(np.float64) ** 2 + v.astype(np.float64) ** 2)))
        scale = self.speed / peak if peak > 0 else 0.0
        u = (u * scale).astype(np.float32)
        v = (v * scale).astype(np.float32)
        if self.density_layer:
            rho = np.clip(terrain.named(self.density_layer, "density_layer"), 0, 1)
        else:
            rho = 0.5 * (_noise(terrain, ctx, self.density_wavelength) + 1.0)
        res = simulate_euler(
            rho.astype(np.float32),
            u,
            v,
            cell_size=cs,
            time=self.time,
            cfl=self.cfl,
            boundary=EulerBoundary(self.boundary),
            progress=ctx.progress,
        )
        if EulerInterpretation(self.interpretation) is EulerInterpretation.DENSITY:
            c = self.height * res.density.astype(np.float64)
        else:
            along = velocity_along(res.u, res.v, azimuth_deg=self.azimuth)
            c = self.height * along.astype(np.float64) / self.speed
        out = self._blend(terrain, c.astype(np.float32), self.height)
        return out.with_history(
            f"hydro.euler: {res.steps} steps to t = {res.time:g} s (largest dt {res.max_dt:.3g}"
            f" s, CFL bound {res.cfl_dt_min:.3g} s), max relative divergence "
            f"{res.max_divergence:.2g}"
        )


# ---- Burgers ------------------------------------------------------------------------------


@register_stage("hydro.burgers")
@dataclass(frozen=True, kw_only=True)
class BurgersLayer(_HydroLayer):
    """Inviscid Burgers steepening along a direction: escarpments, dune faces, ridges.

    Wraps :func:`~landforge.hydrodynamics.burgers.burgers_layer` (the paper's eq. 3,
    ``u_t + u u_x = 0``, Godunov finite volumes on the grid rotated so its rows run
    toward ``azimuth``). The initial profile ``u0`` is the ``source`` layer in metres, or
    fBm of ``wavelength`` and amplitude ``height``; each value moves toward ``azimuth`` at a
    speed equal to itself, so high ground overtakes low ground and the profile steepens into
    fronts (shocks) that face the direction of travel, with long back slopes behind them.
    Time is in units of the first shock's time ``t* = -1 / min(du0/dx)``: at
    ``breaking_times = 1`` the steepest slope has just become a step, beyond it the fronts
    grow and merge. ``front_width`` > 0 adds viscosity (``nu = front_width * range(u0) /
    2``) so the fronts are rounded over about that many metres. The contribution is the
    evolved profile, in the units of ``u0``; its mean is conserved.

    Examples
    --------
    >>> import numpy as np
    >>> from landforge.core import Context, Terrain
    >>> t = Terrain.empty((16, 64), 30.0).with_layers(elevation=np.zeros((16, 64), np.float32))
    >>> out = BurgersLayer(wavelength=600.0).apply(t, Context.for_step(0, "b"))
    >>> out["burgers_layer"].shape
    (16, 64)
    """

    azimuth: Azimuth = 90.0
    source: Annotated[str, Param("Layer of the initial profile, m (empty = fBm).")] = ""
    wavelength: Annotated[float, Param("Wavelength of the fBm profile.", unit="m", gt=0)] = 3000.0
    octaves: Annotated[int, Param("Octaves of the fBm profile.", ge=1, le=12)] = 4
    height: Annotated[
        float, Param("Amplitude of the fBm profile (and the blend's unit).", unit="m", gt=0)
    ] = 100.0
    breaking_times: Annotated[
        float, Param("Time in units of the first shock's time t*.", unit="1", ge=0, le=1000)
    ] = 2.0
    front_width: Annotated[
        float, Param("Width over which viscosity rounds the fronts (0 = sharp).", unit="m", ge=0)
    ] = 0.0
    cfl: Annotated[float, Param("Courant number of the time step.", unit="1", gt=0, le=1)] = 0.9
    output: Annotated[str, Param("Layer the contribution is written to.")] = "burgers_layer"
    blend: BlendParam = BlendMode.ADD
    weight: Weight = 1.0
    mask: MaskParam = ""

    def _names(self) -> dict[str, tuple[str, bool]]:
        return {**super()._names(), "source": (self.source, True)}

    def _reads(self) -> tuple[LayerUse, ...]:
        if self.source:
            return (LayerUse(self.source, Intent.READ, "Initial profile, m."),)
        return ()

    def apply(self, terrain: Terrain, ctx: Context) -> Terrain:
        """Return the terrain with the Burgers contribution written and blended."""
        self.check()
        cs = terrain.domain.cell_size
        if self.source:
            u0 = terrain.named(self.source, "source").astype(np.float32)
        else:
            u0 = (self.height * _noise(terrain, ctx, self.wavelength, self.octaves)).astype(
                np.float32
            )
        t_star = breaking_time(u0, cell_size=cs, azimuth=self.azimuth)
        t = self.breaking_times * t_star if np.isfinite(t_star) else 0.0
        span = float(u0.max() - u0.min())
        nu = self.front_width * span / 2.0
        z = burgers_layer(
            u0, cell_size=cs, azimuth_deg=self.azimuth, time=t, viscosity=nu, cfl=self.cfl
        )
        out = self._blend(terrain, z, self.height)
        return out.with_history(
            f"hydro.burgers: t = {t:.4g} s = {self.breaking_times:g} t* (t* = {t_star:.4g} s) "
            f"toward {self.azimuth:g} deg, viscosity {nu:.3g} m2/s"
        )


def breaking_time(u0: NDArray[np.float32], *, cell_size: float, azimuth: float) -> float:
    """The first-shock time ``t* = -1 / min(du0/dx)`` of ``u0`` moving toward ``azimuth``.

    The derivative along the direction of travel is the centred-difference gradient
    projected on it (compass azimuth: east is +col, north is -row). Infinite where the
    profile nowhere descends along the direction (it never breaks).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(64) * 10.0
    >>> u0 = np.tile(np.sin(2 * np.pi * x / 640.0), (4, 1)).astype(np.float32)
    >>> round(breaking_time(u0, cell_size=10.0, azimuth=90.0) * 2 * np.pi / 640.0, 2)
    1.0
    """
    gy, gx = np.gradient(u0.astype(np.float64), cell_size)
    a = np.deg2rad(azimuth)
    lo = float((gx * np.sin(a) - gy * np.cos(a)).min())
    return -1.0 / lo if lo < 0 else float("inf")


# ---- KdV ----------------------------------------------------------------------------------


class KdVInit(StrEnum):
    """The initial profile of ``hydro.kdv``."""

    SOLITONS = "solitons"
    NOISE = "noise"
    LAYER = "layer"


@register_stage("hydro.kdv")
@dataclass(frozen=True, kw_only=True)
class KdVLayer(_HydroLayer):
    """Korteweg-de Vries solitons along a direction: regular dune and ridge trains.

    Wraps :func:`~landforge.hydrodynamics.kdv.kdv_layer` (the paper's eq. 4, ``u_t + alpha
    u u_x + u_xxx = 0``, spectral ETDRK4 on the grid rotated so its rows run toward
    ``azimuth``). The equation is dimensionless: one unit of ``x`` is ``length_scale``
    metres and one unit of ``u`` is ``height`` metres. The initial profile is a train of
    solitons of the given ``amplitudes`` (metres) ``spacing`` metres apart, the crests
    shifted across the map by fBm of ``transverse`` metres so they are not straight; or
    fBm of ``wavelength`` and amplitude ``height`` (``init = "noise"``), which breaks up into
    a train of solitons; or the ``source`` layer in metres. A soliton of amplitude ``a``
    travels at ``c = alpha (a / height) / 3`` units per unit time and is about
    ``4 length_scale / sqrt(c)`` metres wide, so taller crests are narrower and faster and
    overtake the others, which is the pattern of real dune fields.

    Examples
    --------
    >>> import numpy as np
    >>> from landforge.core import Context, Terrain
    >>> t = Terrain.empty((16, 64), 30.0).with_layers(elevation=np.zeros((16, 64), np.float32))
    >>> out = KdVLayer(spacing=600.0, time=1.0).apply(t, Context.for_step(0, "k"))
    >>> bool(out["kdv_layer"].max() > 10)
    True
    """

    azimuth: Azimuth = 90.0
    init: Annotated[KdVInit, Param("Initial profile: solitons, noise or a layer.")] = (
        KdVInit.SOLITONS
    )
    amplitudes: Annotated[
        tuple[float, ...], Param("Heights of the initial solitons.", unit="m", gt=0, le=1e4)
    ] = (30.0, 20.0, 12.0)
    spacing: Annotated[float, Param("Distance between soliton crests.", unit="m", gt=0)] = 2000.0
    transverse: Annotated[
        float, Param("Amplitude of the crests' shift across the map.", unit="m", ge=0)
    ] = 300.0
    transverse_wavelength: Annotated[
        float, Param("Wavelength of the crests' shift.", unit="m", gt=0)
    ] = 4000.0
    wavelength: Annotated[float, Param("Wavelength of the fBm profile.", unit="m", gt=0)] = 3000.0
    source: Annotated[str, Param("Layer of the initial profile, m (init = layer).")] = ""
    length_scale: Annotated[
        float, Param("Metres of one dimensionless unit of x.", unit="m", gt=0, le=1e5)
    ] = 60.0
    height: Annotated[
        float,
        Param("Metres of one dimensionless unit of u (and the blend's unit).", unit="m", gt=0),
    ] = 20.0
    alpha: Annotated[float, Param("Nonlinear coefficient alpha (not 0).", unit="1")] = 6.0
    time: Annotated[float, Param("Dimensionless time.", unit="1", ge=0, le=1e4)] = 5.0
    courant: Annotated[
        float,
        Param("Step factor of the ETDRK4 solver (2: a soliton kept to ~0.1 %).", gt=0, le=2),
    ] = 2.0
    output: Annotated[str, Param("Layer the contribution is written to.")] = "kdv_layer"
    blend: BlendParam = BlendMode.ADD
    weight: Weight = 1.0
    mask: MaskParam = ""

    def check(self) -> None:
        """Also reject ``alpha = 0``, no amplitudes, and ``init = layer`` without ``source``."""
        super().check()
        if self.alpha == 0 or not np.isfinite(self.alpha):
            raise ParameterError(f"must be finite and non-zero; got {self.alpha!r}", key="alpha")
        if KdVInit(self.init) is KdVInit.SOLITONS and not self.amplitudes:
            raise ParameterError("needs at least one soliton height", key="amplitudes")
        if KdVInit(self.init) is KdVInit.LAYER and not self.source:
            raise ParameterError("init = 'layer' needs a source layer", key="source")

    def _names(self) -> dict[str, tuple[str, bool]]:
        return {**super()._names(), "source": (self.source, True)}

    def _reads(self) -> tuple[LayerUse, ...]:
        if KdVInit(self.init) is KdVInit.LAYER and self.source:
            return (LayerUse(self.source, Intent.READ, "Initial profile, m."),)
        return ()

    def apply(self, terrain: Terrain, ctx: Context) -> Terrain:
        """Return the terrain with the KdV contribution written and blended."""
        self.check()
        d = terrain.domain
        init = KdVInit(self.init)
        if init is KdVInit.SOLITONS:
            shift = self.transverse * _noise(terrain, ctx, self.transverse_wavelength, 3)
            u0 = soliton_train(
                d.shape,
                cell_size=d.cell_size,
                azimuth_deg=self.azimuth,
                amplitudes=[a / self.height for a in self.amplitudes],
                spacing_m=self.spacing,
                length_scale=self.length_scale,
                alpha=self.alpha,
                transverse=shift,
            )
        elif init is KdVInit.NOISE:
            u0 = _noise(terrain, ctx, self.wavelength, 4)
        else:
            u0 = terrain.named(self.source, "source") / np.float32(self.height)
        u = kdv_layer(
            np.asarray(u0, np.float32),
            cell_size=d.cell_size,
            azimuth_deg=self.azimuth,
            time=self.time,
            alpha=self.alpha,
            length_scale=self.length_scale,
            courant=self.courant,
        )
        c = (self.height * u.astype(np.float64)).astype(np.float32)
        out = self._blend(terrain, c, self.height)
        return out.with_history(
            f"hydro.kdv: t = {self.time:g} toward {self.azimuth:g} deg, alpha {self.alpha:g}, "
            f"{self.length_scale:g} m and {self.height:g} m per unit"
        )


# ---- shallow water ---------------------------------------------------------------------------


class WaterBoundary(StrEnum):
    """What the map's edges do with water."""

    OPEN = "open"
    CLOSED = "closed"


@register_stage("hydro.shallow_water")
@dataclass(frozen=True, kw_only=True)
class ShallowWater(Stage):
    """Shallow-water erosion: rain, 8-neighbour virtual pipes, dissolve, carry, deposit.

    Wraps :func:`~landforge.hydrodynamics.shallow_water.simulate_shallow_water`: water
    flows over the terrain by the virtual-pipe model of Mei, Decaudin & Hu (2007) with
    pipes to all 8 neighbours, and erodes in the paper's three stages: flowing water
    dissolves soil up to its capacity (``capacity * tilt * speed``), carries the suspended
    sediment with the water, and deposits it where the capacity falls. Rain, evaporation
    and outflow at open edges close the water budget; rock plus sediment is conserved.
    ``hardness`` names an optional 0..1 layer that resists dissolving.

    Examples
    --------
    >>> import numpy as np
    >>> from landforge.core import Context, Terrain
    >>> z = np.add.outer(np.linspace(50, 0, 24), np.zeros(24)).astype(np.float32)
    >>> t = Terrain.empty((24, 24), 10.0).with_layers(elevation=z)
    >>> out = ShallowWater(iterations=50).apply(t, Context.for_step(0, "w"))
    >>> bool(out["water_depth"].max() > 0)
    True
    """

    uses = (
        LayerUse("elevation", Intent.READWRITE, "Bed heights, eroded and deposited."),
        LayerUse("water_depth", Intent.WRITE, "Water depth at the end, m."),
        LayerUse("sediment", Intent.WRITE, "Suspended sediment at the end, m."),
        LayerUse("flow_speed", Intent.WRITE, "Water speed at the end, m/s."),
        LayerUse("erosion_amount", Intent.WRITE, "Net bed lowered, m (>= 0)."),
        LayerUse("deposition_amount", Intent.WRITE, "Net bed raised, m (>= 0)."),
    )

    iterations: Annotated[int, Param("Number of water iterations.", ge=1, le=1_000_000)] = 300
    dt: Annotated[
        float, Param("Time step of an iteration (substepped when unstable).", unit="s", gt=0)
    ] = 3.0
    rain: Annotated[float, Param("Rain per iteration.", unit="mm", ge=0, le=1e4)] = 1.0
    evaporation: Annotated[
        float, Param("Fraction of the water evaporated per iteration.", unit="1", ge=0, lt=1)
    ] = 0.005
    capacity: Annotated[
        float, Param("Sediment capacity: metres carried per m/s of speed.", unit="s", ge=0)
    ] = 10.0
    dissolving: Annotated[
        float,
        Param("Fraction of the capacity shortfall dissolved per iteration.", unit="1", ge=0, le=1),
    ] = 0.05
    deposition: Annotated[
        float,
        Param("Fraction of the excess sediment deposited per iteration.", unit="1", ge=0, le=1),
    ] = 0.3
    friction: Annotated[
        float,
        Param(
            "Bed friction coefficient (~0.04: Manning n 0.05 in 0.3 m of water).",
            unit="1",
            ge=0,
            le=10,
        ),
    ] = 0.04
    hardness: Annotated[str, Param("Layer of resistance, 0..1 (empty = none).")] = ""
    boundary: Annotated[WaterBoundary, Param("open edges drain, closed edges hold water.")] = (
        WaterBoundary.OPEN
    )

    def check(self) -> None:
        """Reject a ``hardness`` name that is not snake_case."""
        _check_name("hardness", self.hardness, empty=True)

    def layer_uses(self) -> tuple[LayerUse, ...]:
        """The class contract and the ``hardness`` layer when one is named."""
        uses = type(self).uses
        if self.hardness:
            uses = (*uses, LayerUse(self.hardness, Intent.READ, "Resistance, 0..1."))
        return uses

    def apply(self, terrain: Terrain, ctx: Context) -> Terrain:
        """Return the eroded terrain with the water, sediment and speed layers."""
        self.check()
        h = terrain.named(self.hardness, "hardness") if self.hardness else None
        r = simulate_shallow_water(
            terrain["elevation"],
            cell_size=terrain.domain.cell_size,
            iterations=self.iterations,
            dt=self.dt,
            rain=self.rain,
            evaporation=self.evaporation,
            capacity=self.capacity,
            dissolving=self.dissolving,
            deposition=self.deposition,
            friction=self.friction,
            hardness=h,
            boundary=str(WaterBoundary(self.boundary)),
            progress=ctx.progress,
        )
        out = terrain.with_layers(
            elevation=r.elevation,
            water_depth=r.water_depth,
            sediment=r.sediment,
            flow_speed=r.flow_speed,
            erosion_amount=r.erosion_amount,
            deposition_amount=r.deposition_amount,
        )
        why = " (dt above the stable bound: substepped)" if r.substeps > r.iterations else ""
        return out.with_history(
            f"hydro.shallow_water: {r.iterations} iterations of {self.dt:g} s in {r.substeps} "
            f"substeps{why}, "
            f"rain {r.rain_volume:.4g} m3, evaporated {r.evaporated_volume:.4g} m3, out "
            f"{r.outflow_volume:.4g} m3, sediment out {r.sediment_outflow_volume:.4g} m3"
        )
