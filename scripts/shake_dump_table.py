#!/usr/bin/env python3
"""P(success | FleX success) / P(success | FleX failure) per category from shake_bench dump files
(one line per grasp: stem, index, FleX label, phase, slip m, turn rad, offset copies held or -1),
with slip / turn limits and a number of offset copies that must also hold, applied afterwards.
Needs numpy (Debian: python3-numpy).
  scripts/shake_dump_table.py DUMP [DUMP ...]"""
import sys

import numpy as np

if len(sys.argv) < 2:
    sys.exit(__doc__)
rows = [line.split() for path in sys.argv[1:] for line in open(path)]
category = np.array([r[0].split("_")[0] for r in rows])
flex = np.array([int(r[2]) for r in rows])
phase = np.array([int(r[3]) for r in rows])
slip = np.array([float(r[4]) for r in rows])
turn = np.array([float(r[5]) for r in rows])
held = np.array([int(r[6]) if len(r) > 6 else -1 for r in rows])
print(f"{len(rows)} grasps; entries: P(success | FleX success) / P(success | FleX failure)")
limits = [("exact pose only", phase == 0), ("+ slip <= 0.03 m", (phase == 0) & (slip <= 0.03)),
          ("+ turn <= 0.3 rad", (phase == 0) & (turn <= 0.3)),
          ("+ slip <= 0.02 m, turn <= 0.2 rad", (phase == 0) & (slip <= 0.02) & (turn <= 0.2))]
for name, holds in limits:
    for copies in range(0, max(held.max(), 0) + 1):
        success = holds & ((held >= copies) | (copies == 0))
        cells = []
        for c in sorted(set(category)) + ["overall"]:
            chosen = np.ones(len(rows), bool) if c == "overall" else category == c
            cells.append(f"{c} {success[chosen & (flex == 1)].mean():.3f} / {success[chosen & (flex == 0)].mean():.3f}")
        print(f"{name}, >= {copies} copies held: " + ", ".join(cells))
