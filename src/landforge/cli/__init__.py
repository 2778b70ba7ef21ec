"""The ``landforge`` command line: one module per command, registered on one group."""
