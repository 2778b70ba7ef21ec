"""End-to-end timing of `landforge generate` on the default preset (process start to files written).

Run: python benchmarks/pipeline.py [--repeat 3]

The first run warms numba's on-disk cache and is reported separately; the figure that
counts is the best of the warm runs. Target: under 3 s at 1025² on this machine.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def time_generate(args: list[str]) -> float:
    """Wall time in seconds of one `landforge generate` process."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "landforge.cli.main", "generate", *args, "-q", "-o", tmp]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        elapsed = time.perf_counter() - t0
        assert (Path(tmp) / "heightmap.png").exists()
    return elapsed


def end_to_end(repeat: int = 3) -> tuple[float, float]:
    """(cold-ish first run, best warm run) of the default preset at 1025²."""
    first = time_generate([])
    warm = min(time_generate([]) for _ in range(repeat))
    return first, warm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    ns = parser.parse_args()
    first, warm = end_to_end(ns.repeat)
    print("| benchmark | first run s | warm best s | target s | ok |")
    print("|---|---:|---:|---:|---|")
    print(
        f"| default preset 1025² end to end | {first:.2f} | {warm:.2f} | 3.00 | "
        f"{'yes' if warm < 3.0 else 'NO'} |"
    )


if __name__ == "__main__":
    main()
