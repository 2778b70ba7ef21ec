"""Geomorphometric analysis of heightmaps."""
