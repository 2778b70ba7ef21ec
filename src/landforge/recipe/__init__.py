"""Recipes (placeholder until recipe module lands)."""
