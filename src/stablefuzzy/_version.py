"""The installed version of stablefuzzy (one source: the package metadata)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("stablefuzzy")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without installation
    __version__ = "0.0.0"

__all__ = ["__version__"]
