"""Fuzzing the measurement CSV reader (as test_fuzz.py does the other readers), and the bad
files of tests/data/bad/measurements-*.csv with the message each must give.

Any input parses, with finite numbers within range and positive standard deviations, or fails
with an InputError whose message is one printable line starting with the file's name.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz import FUZZ, NASTY_NUMBERS, assert_input_error, mutated

from stiffmap.errors import InputError
from stiffmap.identification.measurements import MAX_JOINT_DEG, Measurements, read_measurements

BAD = Path(__file__).parents[1] / "data" / "bad"
SEED = (BAD / "seeds" / "measurements.csv").read_bytes()


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fuzz-measurements")
    shutil.copy(BAD / "seeds" / "measurements.csv", path / "measurements.csv")
    return path


def check(data: Measurements) -> None:
    assert data.n_tests >= 1 and data.joints_deg.shape == (data.n_tests, 6)
    assert np.all(np.isfinite(data.joints_deg)) and np.all(np.abs(data.joints_deg) <= MAX_JOINT_DEG)
    assert np.all(np.isfinite(data.wrench))
    assert data.displacement is not None and np.all(np.isfinite(data.displacement[:, :3]))
    for sigma in (data.sigma_mm, data.sigma_rad):
        assert sigma is None or np.all(sigma > 0)


def run(data: bytes, folder: Path) -> str:
    path = folder / "fuzz-measurements.csv"
    path.write_bytes(data)
    try:
        result = read_measurements(path)
    except InputError as exc:
        assert_input_error(exc, folder)
        return "error"
    check(result)
    return "parsed"


def test_seed_parses(folder: Path) -> None:
    assert run(SEED, folder) == "parsed"


@FUZZ
@given(data=st.binary(max_size=2000))
def test_random_bytes(data: bytes, folder: Path) -> None:
    run(data, folder)


@FUZZ
@given(data=st.data())
def test_mutated_seed(data: st.DataObject, folder: Path) -> None:
    run(data.draw(mutated(SEED)), folder)


@FUZZ
@given(
    row=st.integers(1, 6),
    column=st.integers(0, 19),
    value=st.sampled_from([x.decode() for x in NASTY_NUMBERS]),
)
def test_one_nasty_number(row: int, column: int, value: str, folder: Path) -> None:
    lines = SEED.decode().splitlines()
    cells = lines[row].split(",")
    cells[column] = value
    lines[row] = ",".join(cells)
    outcome = run(("\n".join(lines) + "\n").encode(), folder)
    try:
        plain = float(value)
    except ValueError:
        plain = None
    if plain is None or not np.isfinite(plain):
        assert outcome == "error"


def test_crlf_parses_like_lf(folder: Path) -> None:
    path = folder / "crlf.csv"
    path.write_bytes(SEED.replace(b"\n", b"\r\n"))
    np.testing.assert_array_equal(
        read_measurements(path).displacement,
        read_measurements(folder / "measurements.csv").displacement,
    )


BAD_FILES = {
    "measurements-empty.csv": "the file is empty: expected a header",
    "measurements-no-header.csv": "line 1: no header: expected a header naming",
    "measurements-missing-dz.csv": "line 1: missing column dz_mm",
    "measurements-half-moment.csv": "line 1: the moment columns mx_Nmm, my_Nmm, mz_Nmm must be",
    "measurements-unknown-column.csv": "line 1: unknown column 'sigma_deg' \\(column 20\\)",
    "measurements-nan.csv": "line 4, column fy_N: expected a finite number, got 'nan'",
    "measurements-text.csv": "line 5, column dx_mm: expected a finite number, got '0.1mm'",
    "measurements-zero-sigma.csv": "line 3, column sigma_mm: expected a number > 0",
    "measurements-huge-joint.csv": "line 2, column j3_deg: expected a number within ±10000",
    "measurements-short-row.csv": "line 8: expected 20 values",
    "measurements-underscore.csv": "line 3, column fx_N: expected a plain decimal number such as "
    "1000, -2.5 or 1.5e3, got '1_000'",
    "measurements-tiny-sigma.csv": "line 4, column sigma_mm: expected a standard deviation ≥ "
    "1e-12, got 1e-300",
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_file(name: str) -> None:
    with pytest.raises(InputError, match=BAD_FILES[name]) as info:
        read_measurements(BAD / name)
    assert str(info.value).startswith(str(BAD / name)) and "\n" not in str(info.value)


def test_a_plan_has_no_displacements(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="a plan has no displacement columns, got dx_mm"):
        read_measurements(BAD / "seeds" / "measurements.csv", displacements=False)


def test_the_bad_files_are_made_by_make_measurement_files(tmp_path: Path) -> None:
    """make_measurement_files.py makes exactly the measurements-*.csv files kept."""
    spec = importlib.util.spec_from_file_location("make_m", BAD / "make_measurement_files.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    (tmp_path / "seeds").mkdir()
    shutil.copy(BAD / "seeds" / "measurements.csv", tmp_path / "seeds" / "measurements.csv")
    module.HERE = tmp_path
    module.main()
    kept = sorted(p.name for p in BAD.glob("measurements-*"))
    assert kept == sorted(BAD_FILES)
    assert sorted(p.name for p in tmp_path.glob("measurements-*")) == kept
    for name in kept:
        assert (tmp_path / name).read_bytes() == (BAD / name).read_bytes(), name
