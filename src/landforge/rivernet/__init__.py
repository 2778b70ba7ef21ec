"""Hydrology-first terrain (seed 002, Génevaux et al. 2013): river networks first, relief after."""
