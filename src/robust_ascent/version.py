"""The package's version (one place: the face, run files and the report read it)."""

__version__ = "0.1.0"
