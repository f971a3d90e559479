"""Coverage-guided fuzzing (atheris / libFuzzer) of stiffmap's four file readers.

Each input picks a reader (robot file, study file, G-code, points CSV) and either stands as the
whole file or is spliced into a valid seed from tests/data/bad/seeds/. The file is written to a
temporary folder that also holds the seeds (so a study finds the files it names), the reader is
called, and only a parse or an InputError whose message is one line naming a file of that
folder is accepted: anything else is a crash that libFuzzer reports and saves.

Set up and run (a venv of its own; atheris ships Linux wheels):

    python3 -m venv /tmp/fuzzvenv && /tmp/fuzzvenv/bin/pip install atheris -e .
    /tmp/fuzzvenv/bin/python fuzz/fuzz_readers.py -atheris_runs=100000
    /tmp/fuzzvenv/bin/python fuzz/fuzz_readers.py -max_total_time=300 -rss_limit_mb=2048

libFuzzer's own flags apply (``-max_len``, ``-timeout``, ``-rss_limit_mb``, a corpus folder).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import unicodedata
from pathlib import Path

import atheris

with atheris.instrument_imports(include=["stiffmap"]):
    import stiffmap
    from stiffmap.errors import InputError

SEEDS = Path(__file__).resolve().parent.parent / "tests" / "data" / "bad" / "seeds"
KINDS = [
    ("robot", "robot.toml", "fuzz-robot.toml", stiffmap.Robot.from_file),
    ("study", "study.toml", "fuzz-study.toml", stiffmap.load_study),
    ("gcode", "part.gcode", "fuzz.gcode", stiffmap.read_gcode),
    ("csv", "points.csv", "fuzz.csv", stiffmap.read_points_csv),
]
FOLDER = Path(tempfile.mkdtemp(prefix="stiffmap-fuzz-"))
for seed in SEEDS.iterdir():
    shutil.copy(seed, FOLDER / seed.name)
SEED_BYTES = [(SEEDS / seed).read_bytes() for _, seed, _, _ in KINDS]


def check_message(exc: InputError) -> None:
    message = str(exc)
    if not message.startswith(str(FOLDER)):
        raise AssertionError(f"the message does not name the file: {message!r}")
    if len(message.splitlines()) != 1 or any(
        unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in message
    ):
        raise AssertionError(f"the message is not one line: {message!r}")


def test_one_input(data: bytes) -> None:
    fdp = atheris.FuzzedDataProvider(data)
    k = fdp.ConsumeIntInRange(0, len(KINDS) - 1)
    _, _, name, reader = KINDS[k]
    if fdp.ConsumeBool():  # splice the rest into the seed
        seed = SEED_BYTES[k]
        at = fdp.ConsumeIntInRange(0, len(seed))
        cut = fdp.ConsumeIntInRange(0, 64)
        content = seed[:at] + fdp.ConsumeBytes(fdp.remaining_bytes()) + seed[at + cut :]
    else:
        content = fdp.ConsumeBytes(fdp.remaining_bytes())
    path = FOLDER / name
    path.write_bytes(content)
    try:
        reader(path)
    except InputError as exc:
        check_message(exc)


def main() -> None:
    atheris.Setup(sys.argv, test_one_input)
    try:
        atheris.Fuzz()
    finally:
        shutil.rmtree(FOLDER, ignore_errors=True)


if __name__ == "__main__":
    main()
