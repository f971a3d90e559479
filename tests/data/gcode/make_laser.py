"""Write ``laser-engrave.nc``: a GRBL laser job in the style laser CAM tools write for GRBL
(LightBurn, LaserGRBL): words without spaces, the power S on each move, F and S before the
coordinates on some lines, arcs, modal raster lines without a G word.

    python3 tests/data/gcode/make_laser.py

The output is deterministic (a seeded ``random.Random``) and 1.3 MB, 100,000 lines.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

OUT = Path(__file__).with_name("laser-engrave.nc")


def main() -> None:
    rng = random.Random(26)
    lines = [
        "; GRBL laser job: vector cuts, arcs and a raster fill",
        "G00 G17 G40 G21 G54",
        "G90",
        "M4",
    ]
    # Vector cuts: closed polygons at cutting power, F and S given first on the first move.
    for shape in range(300):
        cx, cy = rng.uniform(20, 380), rng.uniform(20, 280)
        radius = rng.uniform(2, 15)
        sides = rng.randint(5, 40)
        lines.append(f"; Cut shape {shape + 1}")
        lines.append(f"G0X{cx + radius:.3f}Y{cy:.3f}")
        power = rng.choice((600, 800, 1000))
        lines.append(f"G1 F{rng.choice((300, 600, 900))} S{power} X{cx + radius:.3f} Y{cy:.3f}")
        for k in range(1, sides + 1):
            a = 2 * math.pi * k / sides
            lines.append(
                f"G1X{cx + radius * math.cos(a):.3f}Y{cy + radius * math.sin(a):.3f}S{power}"
            )
        lines.append("M5 S0" if shape % 50 == 49 else "S0")
    # Arcs: circles and rounded slots cut as G2/G3 with centre offsets.
    for hole in range(2000):
        cx, cy = rng.uniform(20, 380), rng.uniform(20, 280)
        r = rng.uniform(1, 6)
        lines.append(f"G0X{cx - r:.3f}Y{cy:.3f}")
        lines.append(f"G2X{cx + r:.3f}Y{cy:.3f}I{r:.3f}J0S800F600")
        lines.append(f"G2X{cx - r:.3f}Y{cy:.3f}I{-r:.3f}J0")
        if hole % 4 == 0:
            lines.append(f"G3 X{cx - r:.3f} Y{cy + 2 * r:.3f} I0 J{r:.3f} S500")
    # Raster fill: bidirectional scan lines, each pixel run a modal move with its power.
    y = 10.0
    forward = True
    while len(lines) < 99_997:
        x0, x1 = (10.0, 110.0) if forward else (110.0, 10.0)
        lines.append(f"G0X{x0:.2f}Y{y:.2f}S0")
        lines.append("G1F6000")
        x = x0
        step = 1 if forward else -1
        while (x - x1) * step < 0 and len(lines) < 99_997:
            x = (
                min(x + rng.uniform(0.5, 4.0), x1)
                if forward
                else max(x - rng.uniform(0.5, 4.0), x1)
            )
            lines.append(f"X{x:.2f}S{rng.choice((0, 0, 120, 250, 400, 650, 900))}")
        y += 0.1
        forward = not forward
    lines += ["M5 S0", "G0 X0 Y0", "M2"]
    OUT.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
