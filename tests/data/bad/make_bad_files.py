"""Write the corpus of nasty input files in this folder from the valid seeds in seeds/.

Run ``python tests/data/bad/make_bad_files.py`` after changing a seed; the output is
deterministic. The 10 MB-line files are not kept here: tests/test_bad_inputs.py makes them.
"""

from __future__ import annotations

import random
from pathlib import Path

HERE = Path(__file__).parent
SEEDS = HERE / "seeds"


def main() -> None:
    robot = (SEEDS / "robot.toml").read_text()
    study = (SEEDS / "study.toml").read_text()
    for name in ("robot.toml", "part.gcode", "points.csv"):  # the study files live here
        study = study.replace(f'file = "{name}"', f'file = "seeds/{name}"')
    gcode = (SEEDS / "part.gcode").read_text()
    points = (SEEDS / "points.csv").read_text()
    junk = bytes([0, 255, 254, 7]) + random.Random(7).randbytes(508)
    first_joint = robot.index("[[joint]]")

    def joint1(old: str, new: str) -> str:
        """``robot`` with ``old`` replaced by ``new`` in the first [[joint]] table only."""
        head, tail = robot[:first_joint], robot[first_joint:]
        assert old in tail
        return head + tail.replace(old, new, 1)

    def sub(text: str, old: str, new: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    files: dict[str, str | bytes] = {
        # robot files
        "robot-empty.toml": b"",
        "robot-junk.toml": junk,
        "robot-utf16.toml": robot.encode("utf-16"),
        "robot-crlf.toml": robot.replace("\n", "\r\n").encode(),
        "robot-nan.toml": joint1("d = 1070.0", "d = nan"),
        "robot-inf.toml": joint1("stiffness = 1.0e6", "stiffness = inf"),
        "robot-1e999.toml": joint1("a = 340.0", "a = 1e999"),
        "robot-huge-int.toml": joint1("d = 1070.0", "d = 1" + "0" * 400),
        "robot-overflow.toml": sub(
            joint1("d = 1070.0", "d = 1e306"), 'length = "mm"', 'length = "m"'
        ),
        "robot-negative-stiffness.toml": joint1("stiffness = 1.0e6", "stiffness = -1.0e6"),
        "robot-wrong-type.toml": joint1("lower = -150.0", 'lower = "-150"'),
        "robot-huge-stiffness.toml": joint1("stiffness = 1.0e6", "stiffness = 1e305"),
        "robot-huge-alpha.toml": joint1("alpha = 90.0", "alpha = 1e300"),
        "robot-huge-limits.toml": joint1(
            "lower = -150.0\nupper = 150.0", "lower = -1e6\nupper = 1e6"
        ),
        "robot-home-outside.toml": joint1("home = 0.0", "home = 170.0"),
        "robot-hex.toml": joint1("d = 1070.0", "d = 0x42E"),
        "robot-binary.toml": sub(
            joint1("home = 0.0", "home = 0.0  # =0x0 in a comment\nsign = 0b1"),
            'angle = "deg"',
            'angle = "deg"\nnote = "=0o7 in a string"',
        ),
        "robot-underscore.toml": joint1("d = 1070.0", "d = 1_070.0"),
        "robot-missing-units.toml": sub(
            robot, '[units]\nlength = "mm"\nangle = "deg"\njoint_stiffness = "N*m/rad"\n', ""
        ),
        "robot-missing-tool.toml": sub(robot, "[tool]\nxyz = [0.0, 0.0, 235.0]\n", "[tool]\n"),
        "robot-five-joints.toml": robot[: robot.rindex("[[joint]]")],
        "robot-duplicate-key.toml": joint1("a = 340.0", "a = 340.0\na = 341.0"),
        "robot-unknown-key.toml": joint1("stiffness = 1.0e6", "stifness = 1.0e6"),
        "robot-deep.toml": "x = " + "[" * 5000 + "]" * 5000 + "\n" + robot,
        "robot-empty-range.toml": joint1("home = 0.0", "home = 0.0\noffset = 1e20"),
        "robot-convention.toml": sub(robot, "[units]", 'convention = "craig"\n\n[units]'),
        "robot-singular-coupling.toml": sub(
            robot,
            "[tool]",
            "[controller]\nj1 = { j1 = 1.0, j2 = 1.0 }\nj2 = { j1 = 1.0, j2 = 1.0 }\n\n[tool]",
        ),
        # study files (they name seeds/robot.toml, seeds/part.gcode and seeds/points.csv)
        "study-empty.toml": b"",
        "study-junk.toml": junk,
        "study-utf16.toml": study.encode("utf-16"),
        "study-crlf.toml": study.replace("\n", "\r\n").encode(),
        "study-bom.toml": b"\xef\xbb\xbf" + study.encode(),
        "study-nan.toml": sub(study, "angles = [0, 60, 120]", "angles = [0, nan, 120]"),
        "study-hex.toml": sub(study, "cube = 200.0", "cube = 0xC8"),
        "study-inf.toml": sub(study, "cube = 200.0", "cube = inf"),
        "study-huge-mass.toml": sub(study, "mass_kg = 226.8", "mass_kg = 1e300"),
        "study-huge-force.toml": sub(
            study, "process_force = [0.0, 0.0, 10.0]", "process_force = [0.0, 0.0, 1e305]"
        ),
        "study-1e999.toml": sub(study, "width = 100.0", "width = 1e999"),
        "study-huge-grid.toml": sub(study, "x = [-500.0, 500.0]", "x = [-1e300, 1e300]"),
        "study-huge-zigzag.toml": sub(study, "overlap = 0.3", "overlap = 0.99999999999"),
        "study-missing-study.toml": study[: study.index("[[study]]")],
        "study-missing-path.toml": sub(
            study,
            '[study.path]\nkind = "zigzag"\nlength = 100.0\nwidth = 100.0\nheight = 30.0\n'
            "layer = 10.0\ntrack_width = 20.0\noverlap = 0.3\n",
            "",
        ),
        "study-duplicate-key.toml": sub(study, 'index = "paper"', 'index = "paper"\nindex = "x"'),
        "study-unknown-key.toml": sub(study, 'index = "paper"', 'idx = "paper"'),
        "study-bad-gcode.toml": sub(study, 'file = "seeds/part.gcode"', 'file = "path-nan.gcode"'),
        "study-no-robot-file.toml": sub(study, "seeds/robot.toml", "nobot.toml"),
        "study-duplicate-angles.toml": sub(study, "angles = [0, 60, 120]", "angles = [0, 60, 0]"),
        "study-name-control.toml": sub(study, 'name = "zigzag"', 'name = "a\\u0000b"'),
        # G-code files
        "path-empty.gcode": b"",
        "path-junk.gcode": junk,
        "path-utf16.gcode": gcode.encode("utf-16"),
        "path-crlf.gcode": gcode.replace("\n", "\r\n").encode(),
        "path-nan.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 Xnan Y5 E2"),
        "path-inf.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 X10 Yinf E2"),
        "path-huge.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 X10 Y" + "9" * 400 + " E2"),
        "path-no-feed.gcode": "G21 G90\nG0 X1 Y1\nG0 X2\n",
        "path-duplicate-word.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 X10 Y5 X12 E2"),
        "path-unknown-gcode.gcode": sub(gcode, "G1 X10 Y5 E2", "G5 X10 Y5 E2"),
        "path-unclosed-comment.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 X10 Y5 E2 (no end"),
        "path-control-character.gcode": sub(gcode, "G1 X10 Y5 E2", "G1 X10 Y5 E2 \x1b[31m"),
        "path-huge-arc.gcode": "G1 X1\nG2 X1 Y0 I999999999\n",
        # points CSV files
        "points-empty.csv": b"",
        "points-junk.csv": junk,
        "points-utf16.csv": points.encode("utf-16"),
        "points-crlf.csv": points.replace("\n", "\r\n").encode(),
        "points-cr-only.csv": points.replace("\n", "\r").encode(),
        "points-nan.csv": sub(points, "20,0,0,0,0,-1", "20,nan,0,0,0,-1"),
        "points-inf.csv": sub(points, "20,0,0,0,0,-1", "20,0,-inf,0,0,-1"),
        "points-1e999.csv": sub(points, "20,0,0,0,0,-1", "1e999,0,0,0,0,-1"),
        "points-huge.csv": sub(points, "20,0,0,0,0,-1", "20,1e308,0,0,0,-1"),
        "points-huge-axis.csv": sub(points, "20,0,0,0,0,-1", "20,0,0,1e308,0,-1"),
        "points-no-header.csv": points[points.index("\n") + 1 :],
        "points-missing-column.csv": "x,y\n0,0\n1,1\n",
        "points-duplicate-column.csv": sub(points, "x,y,z,i,j,k", "x,y,z,i,j,x"),
        "points-unknown-column.csv": sub(points, "x,y,z,i,j,k", "x,y,z,i,j,w"),
        "points-short-row.csv": sub(points, "20,0,0,0,0,-1", "20,0,0"),
        "points-one-point.csv": "x,y,z\n1,2,3\n1,2,3\n",
        "points-underscore.csv": sub(points, "20,0,0,0,0,-1", "1_000,0,0,0,0,-1"),
        "points-hex.csv": sub(points, "20,0,0,0,0,-1", "20,0x10,0,0,0,-1"),
        "points-infinity.csv": sub(points, "20,0,0,0,0,-1", "20,0,Infinity,0,0,-1"),
        "points-arabic-digits.csv": sub(points, "20,0,0,0,0,-1", "\u0662\u0660,0,0,0,0,-1"),
    }
    for name, content in files.items():
        data = content.encode() if isinstance(content, str) else content
        (HERE / name).write_bytes(data)


if __name__ == "__main__":
    main()
