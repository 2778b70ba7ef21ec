"""noise stages (being written)."""
