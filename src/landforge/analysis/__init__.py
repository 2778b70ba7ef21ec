"""Geomorphometric analysis of heightmaps: how river-like is a terrain?

:func:`analyze` computes, for any heightmap (generated or a real DEM), closed
depressions, Hack's exponent, channel concavity (slope-area and χ), Horton ratios,
the drainage-area exceedance exponent, drainage density, hypsometry, the power
spectrum exponent and slope statistics, and compares them with literature ranges
(:data:`LITERATURE`). See ``docs/analysis.md``.

Examples
--------
>>> import numpy as np
>>> from landforge.analysis import analyze
>>> report = analyze(np.add.outer(np.arange(32.0), np.arange(32.0)), cell_size=10.0)
>>> report.depression_fraction
0.0
"""

from landforge.analysis.concavity import (
    ChiFit,
    SlopeAreaFit,
    channel_slopes,
    chi,
    chi_concavity,
    slope_area_concavity,
)
from landforge.analysis.depressions import DepressionStats, depression_statistics
from landforge.analysis.network import (
    HackFit,
    HortonRatios,
    drainage_density,
    exceedance_exponent,
    hack_exponent,
    horton_ratios,
    link_lengths,
    upstream_length,
)
from landforge.analysis.plot import plot_report
from landforge.analysis.report import (
    LITERATURE,
    Curves,
    Range,
    Report,
    analyze,
    default_channel_threshold,
)
from landforge.analysis.routing import Routing, route
from landforge.analysis.surface import (
    SlopeStats,
    SpectrumFit,
    hypsometric_curve,
    hypsometric_integral,
    power_spectrum,
    slope_statistics,
    spectral_exponent,
)

__all__ = [
    "LITERATURE",
    "ChiFit",
    "Curves",
    "DepressionStats",
    "HackFit",
    "HortonRatios",
    "Range",
    "Report",
    "Routing",
    "SlopeAreaFit",
    "SlopeStats",
    "SpectrumFit",
    "analyze",
    "channel_slopes",
    "chi",
    "chi_concavity",
    "default_channel_threshold",
    "depression_statistics",
    "drainage_density",
    "exceedance_exponent",
    "hack_exponent",
    "horton_ratios",
    "hypsometric_curve",
    "hypsometric_integral",
    "link_lengths",
    "plot_report",
    "power_spectrum",
    "route",
    "slope_area_concavity",
    "slope_statistics",
    "spectral_exponent",
    "upstream_length",
]
