"""Stages hydrology.rivers, lakes, watersheds and carve (being written)."""
