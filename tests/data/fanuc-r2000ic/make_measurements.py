"""Write measurements.csv (stiffmap's measurement format) from the three files of the public
FANUC R-2000iC load-deflection set beside it, unchanged in value:

* joint_angles.csv: the controller's joint values, radians -> j1_deg ... j6_deg (degrees);
* forces.csv: the cable force at the TCP, base frame, N -> fx_N, fy_N, fz_N;
* deltaX.csv: the TCP displacement, base frame, m -> dx_mm, dy_mm, dz_mm (mm).

Run: python tests/data/fanuc-r2000ic/make_measurements.py
"""

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent


def main() -> None:
    def read(name: str) -> np.ndarray:
        return np.loadtxt(HERE / name, delimiter=",", skiprows=1)

    joints = np.degrees(read("joint_angles.csv"))
    force = read("forces.csv")
    moved = read("deltaX.csv") * 1000.0
    header = [f"j{i}_deg" for i in range(1, 7)] + ["fx_N", "fy_N", "fz_N"]
    header += ["dx_mm", "dy_mm", "dz_mm"]
    rows = [",".join(header)]
    for row in np.hstack([joints, force, moved]):
        rows.append(",".join(repr(float(v)) for v in row))
    (HERE / "measurements.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
