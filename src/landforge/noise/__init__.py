"""landforge.noise."""
