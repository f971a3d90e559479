"""Toolpath readers: G-code files and points CSV files."""

from stiffmap.paths.gcode import read_gcode
from stiffmap.paths.pointcsv import read_points_csv, write_points_csv

__all__ = ["read_gcode", "read_points_csv", "write_points_csv"]
