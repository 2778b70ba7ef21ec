"""ops stages (being written)."""
