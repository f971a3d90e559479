"""Outputs of a study: the results table, the paper-style table, figures and an HTML report.
Everything here reads results; nothing computes a pose."""

from stiffmap.report.writer import (
    LOCK_NAME,
    Inputs,
    OutputFolder,
    WriteError,
    atomic_write,
    input_files,
    output_folder,
    save_study,
    write_outputs,
)

__all__ = [
    "LOCK_NAME",
    "Inputs",
    "OutputFolder",
    "WriteError",
    "atomic_write",
    "input_files",
    "output_folder",
    "save_study",
    "write_outputs",
]
