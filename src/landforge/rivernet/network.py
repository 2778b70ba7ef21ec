"""The river network graph of the hydrology-first method (seed 002, Génevaux et al. 2013).

A :class:`RiverNetwork` is a forest of trees whose roots are the river mouths on the
domain contour. Nodes are points in world metres ``(x, y)`` (``x`` along the grid's
columns, ``y`` along its rows) with an elevation; every non-mouth node has exactly one
``parent``, the next node downstream. Edges are ``(child, parent)`` pairs, so water runs
from a node to its parent.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError

__all__ = ["RiverNetwork", "strahler_numbers"]


def strahler_numbers(parent: NDArray[np.integer]) -> NDArray[np.int32]:
    """Horton-Strahler number of every node of a forest given by ``parent`` (-1 at roots).

    A leaf is 1; a node takes the largest number ``k`` of its children, or ``k + 1`` when
    two or more children carry ``k``.

    Examples
    --------
    >>> strahler_numbers(np.array([-1, 0, 0, 1, 1, 2, 2]))
    array([3, 2, 2, 1, 1, 1, 1], dtype=int32)
    """
    par = np.asarray(parent, dtype=np.int64)
    n = par.size
    if n and (par.max() >= n or par.min() < -1):
        raise ParameterError("parent holds an index outside the network", key="parent")
    depth = np.zeros(n, dtype=np.int64)
    # depth by pointer jumping would be faster; a plain topological order suffices here
    order = _topological_order(par)
    for i in order:  # root first
        p = par[i]
        depth[i] = 0 if p < 0 else depth[p] + 1
    best = np.zeros(n, dtype=np.int32)
    count = np.zeros(n, dtype=np.int32)
    s = np.zeros(n, dtype=np.int32)
    for i in order[::-1]:  # leaves first
        if best[i] == 0:
            s[i] = 1
        else:
            s[i] = best[i] + (1 if count[i] >= 2 else 0)
        p = par[i]
        if p >= 0:
            if s[i] > best[p]:
                best[p], count[p] = s[i], 1
            elif s[i] == best[p]:
                count[p] += 1
    return s


def _topological_order(parent: NDArray[np.int64]) -> NDArray[np.int64]:
    """Node indices with every parent before its children (breadth-first from the roots)."""
    n = parent.size
    children = np.argsort(parent, kind="stable")
    counts = np.bincount(parent[parent >= 0], minlength=n)
    start = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    kids = children[np.count_nonzero(parent < 0) :]
    out = np.empty(n, dtype=np.int64)
    roots = np.flatnonzero(parent < 0)
    out[: roots.size] = roots
    head, tail = 0, roots.size
    while head < tail:
        i = out[head]
        head += 1
        c = kids[start[i] : start[i + 1]]
        out[tail : tail + c.size] = c
        tail += c.size
    if tail != n:
        raise ParameterError("parent has a cycle: not a forest", key="parent")
    return out


@dataclass(frozen=True, eq=False)
class RiverNetwork:
    """A river network: a forest of nodes rooted at the mouths.

    Parameters
    ----------
    xy : ndarray, shape (n, 2), float64
        Node positions, world metres.
    z : ndarray, shape (n,), float64
        Node elevations (river surface), metres; every node is higher than its parent.
    parent : ndarray, shape (n,), int64
        Index of the downstream node, -1 for a mouth.
    priority : ndarray, shape (n,), int32
        Horton-Strahler priority index the growth gave the node (after adjustments).
    basin : ndarray, shape (n,), int32
        Index (0..n_mouths-1) of the mouth the node drains to.
    sketched : ndarray, shape (n,), bool
        Nodes that come from a user-sketched river.
    info : dict
        Growth statistics (attempts, rejections by rule, ...), JSON-able.

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [0.0, 1000.0], [500.0, 1800.0]]),
    ...                    np.array([0.0, 10.0, 25.0]), np.array([-1, 0, 1]))
    >>> net.order.tolist(), net.edges.tolist()
    ([1, 1, 1], [[1, 0], [2, 1]])
    """

    xy: NDArray[np.float64]
    z: NDArray[np.float64]
    parent: NDArray[np.int64]
    priority: NDArray[np.int32] | None = None
    basin: NDArray[np.int32] | None = None
    sketched: NDArray[np.bool_] | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        xy = np.ascontiguousarray(self.xy, dtype=np.float64)
        n = xy.shape[0]
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ParameterError(f"xy must have shape (n, 2), got {xy.shape}", key="xy")
        z = np.ascontiguousarray(self.z, dtype=np.float64)
        par = np.ascontiguousarray(self.parent, dtype=np.int64)
        if z.shape != (n,) or par.shape != (n,):
            raise ParameterError("z and parent must have one value per node", key="z")
        object.__setattr__(self, "xy", xy)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "parent", par)
        order = _topological_order(par)  # validates the forest
        object.__setattr__(self, "_topo", order)
        pri = self.priority
        pri = strahler_numbers(par) if pri is None else np.asarray(pri, dtype=np.int32)
        object.__setattr__(self, "priority", pri)
        basin = self.basin
        if basin is None:
            roots = np.flatnonzero(par < 0)
            rid = np.full(n, -1, dtype=np.int32)
            rid[roots] = np.arange(roots.size, dtype=np.int32)
            for i in order:
                if par[i] >= 0:
                    rid[i] = rid[par[i]]
            basin = rid
        object.__setattr__(self, "basin", np.asarray(basin, dtype=np.int32))
        sk = np.zeros(n, bool) if self.sketched is None else np.asarray(self.sketched, bool)
        object.__setattr__(self, "sketched", sk)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.xy.shape[0])

    @property
    def mouths(self) -> NDArray[np.int64]:
        """Indices of the root nodes (mouths), in basin order."""
        return np.flatnonzero(self.parent < 0)

    @property
    def edges(self) -> NDArray[np.int64]:
        """``(child, parent)`` pairs, shape (n - n_mouths, 2), children in node order."""
        c = np.flatnonzero(self.parent >= 0)
        return np.stack([c, self.parent[c]], axis=1)

    @property
    def topological_order(self) -> NDArray[np.int64]:
        """Node indices with every parent before its children."""
        return self._topo  # type: ignore[attr-defined,no-any-return]

    @property
    def order(self) -> NDArray[np.int32]:
        """Horton-Strahler number of every node, from the topology (:func:`strahler_numbers`)."""
        cached = self.__dict__.get("_order")
        if cached is None:
            cached = strahler_numbers(self.parent)
            object.__setattr__(self, "_order", cached)
        return cached  # type: ignore[no-any-return]

    def children(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """CSR children lists: ``indptr`` (n + 1,) and ``kids``; node ``i``'s children are
        ``kids[indptr[i]:indptr[i + 1]]``, in increasing index."""
        par = self.parent
        c = np.flatnonzero(par >= 0)
        c = c[np.argsort(par[c], kind="stable")]
        counts = np.bincount(par[par >= 0], minlength=self.n)
        indptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(counts, out=indptr[1:])
        return indptr, c

    def accumulate(self, values: NDArray[np.floating]) -> NDArray[np.float64]:
        """Sum of ``values`` over each node and everything upstream of it.

        Examples
        --------
        >>> net = RiverNetwork(np.zeros((3, 2)), np.arange(3.0), np.array([-1, 0, 0]))
        >>> net.accumulate(np.ones(3)).tolist()
        [3.0, 1.0, 1.0]
        """
        acc = np.array(values, dtype=np.float64)
        par = self.parent
        for i in self.topological_order[::-1]:
            if par[i] >= 0:
                acc[par[i]] += acc[i]
        return acc
