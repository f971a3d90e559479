"""Write the corpus's STL parts and slice them with Debian's slicers (see README.md).

    python tests/data/gcode/make_corpus.py            # writes *.stl, then *.gcode

Needs ``prusa-slicer``, ``slic3r`` and ``cura-engine`` + ``cura`` (for Cura's printer
definitions) from Debian; ``make test`` only reads the committed products.
"""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

HERE = Path(__file__).resolve().parent
CURA_DEFS = Path("/usr/share/cura/resources")


def write_stl(path: Path, triangles: list[tuple[tuple[float, float, float], ...]]) -> None:
    """An ASCII STL of ``triangles`` (three (x, y, z) corners each, mm, counter-clockwise)."""
    lines = [f"solid {path.stem}"]
    for a, b, c in triangles:
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        size = math.sqrt(sum(x * x for x in n)) or 1.0
        lines.append("  facet normal " + " ".join(f"{x / size:.6g}" for x in n))
        lines.append("    outer loop")
        lines += [f"      vertex {p[0]:.6g} {p[1]:.6g} {p[2]:.6g}" for p in (a, b, c)]
        lines += ["    endloop", "  endfacet"]
    lines.append(f"endsolid {path.stem}")
    path.write_text("\n".join(lines) + "\n")


def box(sx: float, sy: float, sz: float) -> list:
    """Twelve triangles of the box [0, sx] x [0, sy] x [0, sz], outward normals."""
    p = [(x, y, z) for z in (0, sz) for y in (0, sy) for x in (0, sx)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return [t for a, b, c, d in quads for t in ((p[a], p[b], p[c]), (p[a], p[c], p[d]))]


def cylinder(radius: float, height: float, sides: int = 48) -> list:
    """A closed cylinder about the z axis, its base at z = 0, outward normals."""
    ring = [
        (radius * math.cos(2 * math.pi * k / sides), radius * math.sin(2 * math.pi * k / sides))
        for k in range(sides)
    ]
    out = []
    for k in range(sides):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % sides]
        out += [  # bottom, top, two side triangles
            ((0, 0, 0), (x1, y1, 0), (x0, y0, 0)),
            ((0, 0, height), (x0, y0, height), (x1, y1, height)),
        ]
        out += [
            ((x0, y0, 0), (x1, y1, 0), (x1, y1, height)),
            ((x0, y0, 0), (x1, y1, height), (x0, y0, height)),
        ]
    return out


def run(*command: str, env: dict | None = None) -> None:
    print("$", " ".join(command))
    subprocess.run(command, check=True, env=env)


def main() -> None:
    write_stl(HERE / "plate-20mm.stl", box(20.0, 20.0, 0.8))
    write_stl(HERE / "disc-20mm.stl", cylinder(10.0, 0.8))
    for part in ("plate-20mm", "disc-20mm"):
        stl = str(HERE / f"{part}.stl")
        run(
            "prusa-slicer",
            "--export-gcode",
            "--layer-height",
            "0.2",
            "--first-layer-height",
            "0.2",
            "--center",
            "100,100",
            "--output",
            str(HERE / f"{part}-prusaslicer.gcode"),
            stl,
        )
        run(
            "slic3r",
            "--layer-height",
            "0.2",
            "--first-layer-height",
            "0.2",
            "--print-center",
            "100,100",
            "--output",
            str(HERE / f"{part}-slic3r.gcode"),
            stl,
        )
        env = dict(
            os.environ, CURA_ENGINE_SEARCH_PATH=f"{CURA_DEFS}/definitions:{CURA_DEFS}/extruders"
        )
        run(
            "CuraEngine",
            "slice",
            "-j",
            f"{CURA_DEFS}/definitions/fdmprinter.def.json",
            "-s",
            "layer_height=0.2",
            "-s",
            "layer_height_0=0.2",
            "-s",
            "machine_center_is_zero=false",
            "-s",
            "mesh_position_x=100",
            "-s",
            "mesh_position_y=100",
            "-s",
            "adhesion_type=skirt",
            "-l",
            stl,
            "-o",
            str(HERE / f"{part}-cura.gcode"),
            env=env,
        )


if __name__ == "__main__":
    main()
