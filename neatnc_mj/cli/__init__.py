"""The ``neatnc`` command: one module per command that parses, calls the library once, prints."""
