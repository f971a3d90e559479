"""The installed package's version (``0.0.0`` when run from a source tree without install)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("stiffmap")
    """The installed package's version, e.g. ``"0.1.0"``."""
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"

__all__ = ["__version__"]
