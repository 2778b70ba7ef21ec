"""Hydrodynamic layers over fractal noise (seed 000): Euler flow, shallow water, Burgers, KdV."""
