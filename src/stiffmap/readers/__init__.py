"""Toolpath readers: G-code files and points CSV files."""

from stiffmap.readers.gcode import read_gcode
from stiffmap.readers.pointcsv import read_points_csv, write_points_csv

__all__ = ["read_gcode", "read_points_csv", "write_points_csv"]
