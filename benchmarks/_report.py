"""Printing helpers shared by the benchmark scripts: numbers, tables, one-line errors."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any


def fmt(x: float) -> str:
    """A number with 3 significant digits (thousands separated when large)."""
    if not math.isfinite(x):
        return str(x)
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.3g}" if abs(x) >= 1 else f"{x:.3f}"


def print_table(head: tuple[str, ...], rows: list[tuple[str, ...]], align: str = "") -> None:
    """Aligned columns; ``align`` has one "l" or "r" per column (default: the first
    left-aligned, the rest right-aligned)."""
    align = align or "l" + "r" * (len(head) - 1)
    widths = [max(len(str(r[i])) for r in (head, *rows)) for i in range(len(head))]

    def line(r: tuple[str, ...]) -> str:
        cells = [
            str(c).ljust(w) if a == "l" else str(c).rjust(w)
            for c, w, a in zip(r, widths, align, strict=True)
        ]
        return "  ".join(cells).rstrip()

    print(line(head))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r))


def one_line(exc: BaseException) -> str:
    """An exception as one short line: its type and the first line of its message."""
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:100]


def best(f: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Best wall time of ``repeat`` calls (one untimed warm-up first) and the last result."""
    out = f()
    t_best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t_best = min(t_best, time.perf_counter() - t0)
    return t_best, out


def met(ok: bool) -> str:
    """ "met" or "NOT met"."""
    return "met" if ok else "NOT met"
