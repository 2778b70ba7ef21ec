"""landforge.ops."""
