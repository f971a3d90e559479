"""Write the bad measurement CSV files in this folder from seeds/measurements.csv.

Run ``python tests/data/bad/make_measurement_files.py`` after changing the seed; the output is
deterministic. tests/inputs/test_fuzz_measurements.py reads them and names the expected messages.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).parent


def main() -> None:
    seed = (HERE / "seeds" / "measurements.csv").read_text()
    header, *rows = seed.splitlines()
    names = header.split(",")

    def with_cell(row: int, column: str, value: str) -> str:
        cells = rows[row].split(",")
        cells[names.index(column)] = value
        return "\n".join([header, *rows[:row], ",".join(cells), *rows[row + 1 :]]) + "\n"

    def without(column: str) -> str:
        k = names.index(column)
        drop = lambda line: ",".join(c for i, c in enumerate(line.split(",")) if i != k)  # noqa: E731
        return "\n".join(drop(line) for line in [header, *rows]) + "\n"

    files = {
        "measurements-empty.csv": "",
        "measurements-no-header.csv": "\n".join(rows) + "\n",
        "measurements-missing-dz.csv": without("dz_mm"),
        "measurements-half-moment.csv": without("mz_Nmm"),
        "measurements-unknown-column.csv": seed.replace("sigma_rad", "sigma_deg", 1),
        "measurements-nan.csv": with_cell(2, "fy_N", "nan"),
        "measurements-text.csv": with_cell(3, "dx_mm", "0.1mm"),
        "measurements-zero-sigma.csv": with_cell(1, "sigma_mm", "0"),
        "measurements-huge-joint.csv": with_cell(0, "j3_deg", "1e6"),
        "measurements-short-row.csv": seed + "1,2,3\n",
        "measurements-underscore.csv": with_cell(1, "fx_N", "1_000"),
        "measurements-tiny-sigma.csv": with_cell(2, "sigma_mm", "1e-300"),
    }
    for name, text in files.items():
        (HERE / name).write_text(text)


if __name__ == "__main__":
    main()
