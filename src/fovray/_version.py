"""The package's version, in a leaf module: anything may import it without importing fovray's root."""

__version__ = "0.1.0"
