"""The reader's quick ways (common lines, other word orders, plain arcs) against its general
way: the same moves, kinds and lines, or the same error, on the corpus and on random lines."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import gcode

CORPUS = Path(__file__).parents[1] / "data" / "gcode"
FILES = sorted([*CORPUS.glob("*.gcode"), *CORPUS.glob("*.nc")])


def moves(path: Path, general: bool, flavor: str = "auto") -> tuple[np.ndarray, ...] | str:
    """The reader's moves (points, kinds, lines) of ``path``, every line read the general way
    (``trace_gcode``'s way) or not; the error's text if it refuses the file."""
    try:
        reader = gcode._read(path, str(path), 0.01, flavor, trace=general)
    except InputError as exc:
        return str(exc)
    return tuple(np.array(a) for a in reader.moves())


def assert_same(path: Path, flavor: str = "auto") -> None:
    quick, general = moves(path, False, flavor), moves(path, True, flavor)
    if isinstance(general, str) or isinstance(quick, str):
        assert quick == general
        return
    for a, b in zip(quick, general, strict=True):
        np.testing.assert_array_equal(a, b)


def test_corpus_has_lines_of_each_quick_way() -> None:
    """The corpus holds lines in another word order (Cura's ``G0 F.. X..``, the laser's
    ``G1X..S..``) and plain arcs (``G2X..I..J..S..F..``), so the test below covers them."""
    laser = (CORPUS / "laser-engrave.nc").read_bytes()
    text = (CORPUS / "plate-20mm-cura.gcode").read_bytes()
    for data in (laser, text):
        other = [m[6] is not None for m in gcode._LINE.finditer(data)]
        assert sum(other) > 200
    arcs = [raw for raw in laser.splitlines() if gcode._PLAIN_ARC.fullmatch(raw)]
    assert len(arcs) > 4000


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_corpus_files_read_the_same_either_way(path: Path) -> None:
    assert_same(path)


def number(rng: random.Random) -> str:
    return rng.choice([f"{rng.uniform(-20, 20):.3f}", f"{rng.randint(-9, 9)}", ".5", "-0."])


def random_lines(rng: random.Random, n: int) -> list[str]:
    """``n`` lines of G-code words in random orders: moves, arcs that are valid from any start
    (a full circle by its centre, or an end point with a 500 mm radius), modes; a few
    malformed lines (a word twice, a stray character). A G word is left out (a modal move)
    only where the motion before allows it."""
    out = []
    arc = False  # the modal motion is an arc
    for _ in range(n):
        roll = rng.random()
        if roll < 0.06:
            modes = ["M82", "M83", "G90", "G91", "G92 E0", "G20", "G21", "G28", "M5 S0"]
            modes += ["M104 S200", "M106 S255 ; fan", "N7 M83", "M204 P800 T500", "M83 M82"]
            out.append(rng.choice(modes))
            continue
        if roll < 0.08:
            out.append(rng.choice(["G90.1", "G91.1", "; comment", "", "S0", "N5"]))
            continue
        if roll < 0.3:
            head = rng.choice(["G2", "G3", "G02", "G03", *([""] * 2 * arc)])
            optional = rng.sample(["Z", "E", "F", "S"], rng.randint(0, 3))
            if rng.random() < 0.5:
                centre = [f"{k}{rng.choice('+-')}{rng.uniform(1, 10):.3f}" for k in "IJ"]
                words = [*centre, *(k + number(rng) for k in optional)]
            else:
                ends = [f"X{rng.uniform(1, 20):.3f}", f"Y{rng.uniform(1, 20):.3f}"]
                words = [*ends, rng.choice(["R500", "R-500"]), *(k + "1" for k in optional)]
            arc = True
        else:
            head = rng.choice(["G0", "G1", "G00", "G01", "N10 G1", "g1", *([""] * 3 * (not arc))])
            words = [k + number(rng) for k in rng.sample(["X", "Y", "Z", "E", "F", "S"], 4)]
            arc = arc and not head
        rng.shuffle(words)
        if rng.random() < 0.0005:
            words.append(words[0])  # a word twice: refused
        if rng.random() < 0.0005:
            words.append("&")  # a stray character: refused
        sep = rng.choice([" ", "", "\t", "  "])
        line = sep.join([head, *words]) if head else sep.join(words)
        if rng.random() < 0.1:
            line += rng.choice([" ; note", ";X5", " (paren)", "\r"])
        out.append(line)
    return out


def check_random(tmp_path: Path, seed: int) -> bool:
    """Compare the two ways on the random file of ``seed`` in each flavour; whether the file
    was refused."""
    rng = random.Random(seed)
    text = "\n".join(["G21", "G90", "G1 X0 Y0 Z0", *random_lines(rng, 200)])
    path = tmp_path / f"random-{seed}.gcode"
    path.write_text(text + "\n")
    for flavor in ("marlin", "klipper", "reprap"):
        assert_same(path, flavor)
    return isinstance(moves(path, False), str)


@pytest.mark.parametrize("seed", range(40))
def test_random_lines_read_the_same_either_way(tmp_path: Path, seed: int) -> None:
    """Random files of 200 lines (word orders, spaces, arcs by centre and radius, modes, E
    modes, some malformed lines) in each flavour: the quick ways give what the general way
    gives, moves or the error."""
    check_random(tmp_path, seed)


def test_most_random_files_read_to_their_end(tmp_path: Path) -> None:
    """The random files of the test above are mostly valid: the comparison covers moves."""
    assert sum(check_random(tmp_path, seed) for seed in range(40)) <= 12
