"""The ``neatnc`` command: one module per command, each parsing its options and calling the
library."""
