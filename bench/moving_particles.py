#!/usr/bin/env python3
"""How many particles move, snapshot by snapshot: the most that sleeping could skip.

usage: moving_particles.py RESULT.h5 [CSV]
Reads every particle snapshot of a result file (run the spec with output.snapshot_interval > 0)
and counts the particles whose speed, or rotation speed at the surface, exceeds 0.2 mm/s (the
default sleep speed), 1 mm/s and 5 mm/s. Prints the table and, per stage, the mean fraction above
0.2 mm/s: work that no sleeping criterion with that speed could skip. Writes the table as CSV.
"""
import csv
import sys

import h5py
import numpy as np

THRESHOLDS = [2e-4, 1e-3, 5e-3]  # [m/s]


def main():
    f = h5py.File(sys.argv[1], "r")
    rows = []
    for name in sorted(f["particles"].keys()):
        g = f["particles"][name]
        stage = g.attrs.get("stage", b"")
        stage = (stage.decode() if isinstance(stage, bytes) else str(stage)).replace(" (timed)", "")
        speed = np.maximum(np.linalg.norm(g["velocity"][...], axis=1),
                           np.linalg.norm(g["angular_velocity"][...], axis=1) * g["radius"][...])
        rows.append([float(g.attrs["time"]), stage, len(speed)] + [int((speed > t).sum()) for t in THRESHOLDS])
    head = ["time_s", "stage", "particles"] + [f"above_{t * 1e3:g}_mm_per_s" for t in THRESHOLDS]
    print(" ".join(f"{h:>18s}" for h in head))
    for r in rows:
        print(f"{r[0]:18.3f} {r[1]:>18s} " + " ".join(f"{x:18d}" for x in r[2:]))
    for stage in dict.fromkeys(r[1] for r in rows):
        mine = [r for r in rows if r[1] == stage]
        frac = sum(r[3] for r in mine) / max(1, sum(r[2] for r in mine))
        print(f"{stage}: {len(mine)} snapshots, mean fraction moving faster than 0.2 mm/s {frac:.3f}")
    if len(sys.argv) > 2:
        with open(sys.argv[2], "w", newline="") as out:
            w = csv.writer(out)
            w.writerow(head)
            w.writerows(rows)


if __name__ == "__main__":
    main()
