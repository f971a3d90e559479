"""stiffmap: Cartesian stiffness maps of industrial robots along toolpaths."""

from importlib.metadata import PackageNotFoundError, version

from stiffmap.errors import InputError, StiffmapError

try:
    __version__ = version("stiffmap")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"

__all__ = ["InputError", "StiffmapError", "__version__"]
