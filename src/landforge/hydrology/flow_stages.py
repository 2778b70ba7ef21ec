"""Stages hydrology.fill and hydrology.flow (being written)."""
