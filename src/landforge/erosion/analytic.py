"""Analytical stream-power erosion (Tzathas, Gailleton, Steer & Cordonnier 2024).

:func:`erode_analytic` evaluates the solution of ``dz/dt = U - K A^m S^n`` at a given
time directly, instead of stepping through it: elapsed time is a parameter.

For ``n = 1`` and a fixed flow tree the stream-power law along a flow path is a
linear advection in the *travel-time* coordinate measured upstream from the path's
base level,

    tau(x) = sum over the path from the outlet to x of  L / (K A^m)

(``L`` the D8 step length, ``A`` the drainage area of the donor cell of each step, the
discretisation of fastscape). With the slope clamped at 0 (no erosion where water
flows uphill, e.g. into a lake) the equation ``dz/dt + max(dz/dtau, 0) = U`` is a
Hamilton-Jacobi equation with a convex Hamiltonian, and its solution (Hopf-Lax) is

    z(x, t) = min( U t + min { z0(y) : y on the path, tau(x) - t <= tau(y) <= tau(x) },
                   z_b + U tau(x)   if tau(x) <= t )

with ``z0`` interpolated linearly in ``tau`` at the lower end of the window and ``z_b``
the outlet height (held fixed). Where the initial profile rises upstream the window
minimum is its lower end, and this is the plain advection solution ``z0(tau - t) + U
t`` (``tau >= t``) / steady state ``z_b + U tau`` (``tau < t``; for ``n = 1`` the
steady-state profile ``z_b + (U/K) sum A^-m L``). A cell is never above ``z0 + U t``.

The flow tree depends on the heights, so the solution is iterated: receivers are
taken on the (filled) initial surface, the solution is evaluated, receivers are taken
on the result, and the solution is re-evaluated from ``z0`` on the new tree, until the
tree stops changing or ``iterations`` passes are done. This fixed point converges
slowly on rough surfaces (on a 96² fBm at steady state: 3978 receivers differ between
the last two trees after 2 passes, 627 after 5, 132 after 20); ``multigrid`` levels
(the paper's acceleration) give a better first tree from a coarser solution, and
``segments`` split the time so that the tree can follow the surface.

Hillslope processes follow the fluvial solution as post-passes, as in the paper:
linear diffusion over ``time`` (backward-Euler steps, base level fixed) and a
landslide pass that lowers every cell to at most ``critical_slope`` above each of its
neighbours (material is removed, not deposited).

References
----------
Tzathas, P., Gailleton, B., Steer, P. & Cordonnier, G. (2024). Physically-based
analytical erosion for fast terrain generation. *Computer Graphics Forum* 43(2)
(Eurographics 2024).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.core.errors import LayerError, ParameterError, ShapeError
from landforge.erosion import _analytic_kernels as ak
from landforge.erosion import _fluvial_kernels as fk
from landforge.erosion.fluvial import FILL_EPSILON, _field, _number
from landforge.hydrology.fill import fill_depressions
from landforge.hydrology.routing import d8_receivers, flow_accumulation

__all__ = ["AnalyticResult", "erode_analytic"]

_MAX_DIFFUSION_STEPS = 20
_MAX_TALUS_SWEEPS = 1000


@dataclass(frozen=True, eq=False)
class AnalyticResult:
    """What :func:`erode_analytic` returns.

    Attributes
    ----------
    elevation : (rows, cols) float32
        Heights at ``time``.
    erosion_amount, deposition_amount : (rows, cols) float32
        Net lowering / raising (>= 0, one of them 0 in each cell) against the input
        *plus the uplift the cell received* (``U t``, 0 on base level), as in
        :class:`~landforge.erosion.fluvial.FluvialResult`. Deposition only comes from
        diffusion.
    passes : int
        Flow-tree passes run (solution evaluations).
    converged : bool
        Whether the last pass left the flow tree unchanged.
    tree_changes : int
        Receivers that differed between the last two flow trees (0 when converged;
        -1 when only one pass ran, so nothing was compared).
    diffusion_steps : int
        Backward-Euler diffusion steps run (0 without diffusion).
    talus_sweeps : int
        Raster sweeps of the landslide pass (0 when it is off).
    """

    elevation: NDArray[np.float32]
    erosion_amount: NDArray[np.float32]
    deposition_amount: NDArray[np.float32]
    passes: int
    converged: bool
    tree_changes: int
    diffusion_steps: int
    talus_sweeps: int


def _coarse_guess(
    z0: NDArray[np.float64],
    base2: NDArray[np.bool_],
    cs: float,
    u: float,
    kk: float | NDArray[np.float64],
    t: float,
    m: float,
    iterations: int,
    segments: int,
    levels: int,
) -> NDArray[np.float64]:
    """Initial guess of the flow tree: the solution on a grid half as fine, upsampled."""
    rows, cols = z0.shape
    r2, c2 = rows // 2, cols // 2

    def down(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return a[: 2 * r2, : 2 * c2].reshape(r2, 2, c2, 2).mean(axis=(1, 3))

    mask = base2[: 2 * r2, : 2 * c2].reshape(r2, 2, c2, 2).any(axis=(1, 3))
    coarse = erode_analytic(
        down(z0),
        cell_size=2 * cs,
        uplift=u,
        erodibility=kk if np.ndim(kk) == 0 else down(np.asarray(kk)),
        time=t,
        m=m,
        iterations=iterations,
        segments=segments,
        multigrid=levels - 1,
        boundary=mask,
    ).elevation.astype(np.float64)
    # bilinear upsampling: fine cell centre (i + 0.5) / 2 - 0.5 in coarse index space
    yi = np.clip((np.arange(rows) + 0.5) / 2 - 0.5, 0, r2 - 1)
    xi = np.clip((np.arange(cols) + 0.5) / 2 - 0.5, 0, c2 - 1)
    y0 = np.minimum(yi.astype(np.int64), r2 - 2)
    x0 = np.minimum(xi.astype(np.int64), c2 - 2)
    fy = (yi - y0)[:, None]
    fx = (xi - x0)[None, :]
    a = coarse[np.ix_(y0, x0)]
    b = coarse[np.ix_(y0, x0 + 1)]
    c = coarse[np.ix_(y0 + 1, x0)]
    d = coarse[np.ix_(y0 + 1, x0 + 1)]
    up = (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy
    guess = np.minimum(up, z0 + u * t)
    guess[base2] = z0[base2]
    return np.ascontiguousarray(guess)


def erode_analytic(
    elevation: ArrayLike,
    *,
    cell_size: float,
    uplift: float,
    erodibility: float | ArrayLike,
    time: float,
    m: float = 0.45,
    n: float = 1.0,
    iterations: int = 5,
    diffusivity: float = 0.0,
    critical_slope: float | None = None,
    boundary: str | ArrayLike = "edges",
    segments: int = 1,
    multigrid: int = 0,
    out: NDArray[np.float32] | None = None,
) -> AnalyticResult:
    """Heights after ``time`` years of uplift and stream-power incision, analytically.

    See the module docstring for the solution. Per pass: fill the current surface
    (:func:`~landforge.hydrology.fill.fill_depressions`, ``epsilon =``
    :data:`~landforge.erosion.fluvial.FILL_EPSILON`), D8 receivers on it
    (:func:`~landforge.hydrology.routing.d8_receivers`), drainage area
    (:func:`~landforge.hydrology.routing.flow_accumulation`), travel times along the
    tree, and the windowed-minimum solution evaluated from the initial heights, in
    O(n log depth).

    Parameters
    ----------
    elevation : (rows, cols) array of float
        Initial heights in metres, finite, at least 3 x 3. Never modified.
    cell_size : float
        Cell edge in metres (> 0).
    uplift : float
        Uniform rock uplift rate ``U`` in m/yr (>= 0).
    erodibility : float or (rows, cols) array
        Stream-power coefficient ``K`` (>= 0), in ``m^(1-2m) / yr``. Where it is 0 the
        base-level signal stops: that cell and everything upstream is only uplifted.
    time : float
        Elapsed time ``t`` in years (>= 0).
    m, n : float, optional
        Drainage-area and slope exponents. Only ``n = 1`` is implemented.
    iterations : int, optional
        Most flow-tree passes (>= 1).
    diffusivity : float, optional
        Hillslope diffusivity ``D`` in m²/yr (>= 0), applied after the fluvial
        solution over ``time`` (backward-Euler steps split by direction).
    critical_slope : float, optional
        Landslide threshold (m/m, > 0): after the rest, every cell is lowered to at
        most ``critical_slope * distance`` above each of its 8 neighbours. ``None``
        turns it off.
    boundary : "edges" or (rows, cols) array of bool, optional
        Base-level cells, held fixed: the domain edge, plus the cells of a mask.
    segments : int, optional
        Split ``time`` into this many equal intervals, each solved analytically from
        the result of the previous one (>= 1; default 1, the single evaluation of the
        paper). The solution is exact on a fixed tree, so segments only let the tree
        follow the surface; a few of them bring the result closer to a time-stepped
        solver (:func:`~landforge.erosion.fluvial.erode_fluvial`) when the network
        reorganises a lot.
    multigrid : int, optional
        Coarser levels (>= 0) solved first, as in the paper: the problem is solved on
        the grid halved (2 x 2 block means, cell size doubled) ``multigrid`` times
        over, and each level's result, upsampled bilinearly and capped at ``z0 + U t``,
        gives the first flow tree of the next finer level (the solution itself is
        always evaluated from the initial heights). A level is skipped once a side
        would drop below 16 cells.
    out : (rows, cols) float32 array, optional
        Where to write the elevation.

    Returns
    -------
    AnalyticResult

    Raises
    ------
    ShapeError
        If ``elevation`` is not 2-D of at least 3 x 3, or ``erodibility``, the mask or
        ``out`` does not match it.
    LayerError
        If ``elevation`` holds a value that is not finite.
    ParameterError
        For a value out of range (naming it), and for ``n != 1`` (not implemented).

    Examples
    --------
    >>> z0 = np.add.outer(np.zeros(16), np.linspace(0, 1, 16)).astype(np.float32)
    >>> r = erode_analytic(z0, cell_size=100.0, uplift=1e-3, erodibility=1e-4,
    ...                    time=2e6)
    >>> r.elevation.dtype, bool((r.elevation[0] == z0[0]).all())
    (dtype('float32'), True)
    >>> bool(r.elevation.max() > z0.max()), bool((r.elevation <= z0 + 2e3).all())
    (True, True)
    """
    z_in = np.asarray(elevation)
    if z_in.ndim != 2 or min(z_in.shape) < 3:
        raise ShapeError(f"elevation must be a 2-D array of at least 3 x 3; got {z_in.shape}")
    shape: tuple[int, int] = (int(z_in.shape[0]), int(z_in.shape[1]))
    rows, cols = shape
    size = rows * cols
    z0 = np.ascontiguousarray(z_in, dtype=np.float64).ravel()
    if not np.isfinite(z0).all():
        raise LayerError("elevation holds a value that is not finite (NaN or inf)")
    cs = _number("cell_size", cell_size, strict=True)
    if np.ndim(uplift) != 0:
        raise ParameterError("must be a single number (uniform uplift)", key="uplift")
    u = _number("uplift", uplift)
    k_s, k_a, has_k = _field("erodibility", erodibility, shape)
    t = _number("time", time)
    mv = _number("m", m)
    nv = _number("n", n, strict=True)
    if nv != 1.0:
        raise ParameterError(
            f"only n = 1 is implemented (the linear-advection solution); got {n!r}", key="n"
        )
    if isinstance(iterations, bool) or int(iterations) != iterations or iterations < 1:
        raise ParameterError(f"must be an integer >= 1; got {iterations!r}", key="iterations")
    if isinstance(segments, bool) or int(segments) != segments or segments < 1:
        raise ParameterError(f"must be an integer >= 1; got {segments!r}", key="segments")
    if isinstance(multigrid, bool) or int(multigrid) != multigrid or multigrid < 0:
        raise ParameterError(f"must be an integer >= 0; got {multigrid!r}", key="multigrid")
    dv = _number("diffusivity", diffusivity)
    sc = None if critical_slope is None else _number("critical_slope", critical_slope, strict=True)
    if isinstance(boundary, str):
        if boundary != "edges":
            raise ParameterError(
                f"must be 'edges' or a boolean mask; got {boundary!r}", key="boundary"
            )
        mask = np.zeros(shape, dtype=bool)
    else:
        bm = np.asarray(boundary)
        if bm.shape != shape:
            raise ShapeError(f"boundary mask has shape {bm.shape}; expected {shape}")
        mask = bm.astype(bool)
    if out is not None and (
        out.shape != shape or out.dtype != np.float32 or not out.flags.c_contiguous
    ):
        raise ShapeError(f"out must be a C-contiguous float32 array of shape {shape}")

    base2 = mask.copy()
    base2[0, :] = base2[-1, :] = base2[:, 0] = base2[:, -1] = True
    base = np.ascontiguousarray(base2.ravel()).view(np.uint8)
    z = z0.copy()
    if multigrid > 0 and min(rows, cols) >= 32:
        z = _coarse_guess(
            z0.reshape(shape),
            base2,
            cs,
            u,
            k_a.reshape(shape) if has_k else k_s,
            t,
            mv,
            int(iterations),
            int(segments),
            int(multigrid),
        ).ravel()
    z2 = z.reshape(shape)
    fill_buf = np.empty(shape, dtype=np.float32)
    order = np.empty(size, dtype=np.int64)
    depth = np.empty(size, dtype=np.int64)
    tau = np.empty(size)
    passes = 0
    changes = -1
    nseg = int(segments)
    zs = z0 if nseg == 1 else z0.copy()
    for _ in range(nseg):
        rcv_prev: NDArray[np.int64] | None = None
        changes = -1
        for _ in range(int(iterations)):
            fill_depressions(z2, epsilon=FILL_EPSILON, outlets=base2, out=fill_buf)
            rcv = d8_receivers(fill_buf, outlets=base2)
            if rcv_prev is not None:
                changes = int(ak.same(rcv, rcv_prev))
                if changes == 0:
                    break
            area = flow_accumulation(rcv, cell_area=cs * cs)
            placed, maxd = ak.dfs_travel_times(
                rcv, area, k_a, k_s, has_k, mv, cs, cols, order, depth, tau
            )
            if placed != size:  # pragma: no cover - d8 receivers form a forest
                raise RuntimeError("flow receivers contain a cycle")
            ak.solve_n1(zs, rcv, base, order, depth, tau, maxd, u, t / nseg, z)
            passes += 1
            rcv_prev = rcv
        if nseg > 1:
            zs[:] = z
    converged = changes == 0

    dsteps = 0
    if dv > 0.0 and t > 0.0:
        g_total = dv * t / (cs * cs)
        dsteps = int(min(_MAX_DIFFUSION_STEPS, max(1, math.ceil(g_total))))
        g = g_total / dsteps
        s1 = np.empty(size)
        s2 = np.empty(size)
        for _ in range(dsteps):
            fk.diffuse_implicit(z, base, rows, cols, g, s1, s2)
    sweeps = 0
    if sc is not None:
        sweeps = int(ak.talus_clamp(z, base, rows, cols, cs, sc, _MAX_TALUS_SWEEPS))

    raised = np.where(base.view(np.bool_), 0.0, u * t)
    res = out if out is not None else np.empty(shape, dtype=np.float32)
    ero = np.empty(shape, dtype=np.float32)
    dep = np.empty(shape, dtype=np.float32)
    fk.finish(z, z0, raised, res.reshape(-1), ero.reshape(-1), dep.reshape(-1), size)
    return AnalyticResult(
        elevation=res,
        erosion_amount=ero,
        deposition_amount=dep,
        passes=passes,
        converged=converged,
        tree_changes=changes,
        diffusion_steps=dsteps,
        talus_sweeps=sweeps,
    )
