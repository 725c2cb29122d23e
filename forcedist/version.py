"""The version, from the installed distribution's metadata: pyproject.toml is its one source."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("forcedist")
except PackageNotFoundError:  # imported from a folder that was never installed
    __version__ = "unknown"

__all__ = ["__version__"]
