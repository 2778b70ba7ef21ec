"""io stages (being written)."""
