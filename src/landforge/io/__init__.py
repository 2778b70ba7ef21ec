"""landforge.io."""
