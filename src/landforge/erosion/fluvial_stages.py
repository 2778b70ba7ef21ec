"""fluvial_stages (being written)."""

__all__: list[str] = []
