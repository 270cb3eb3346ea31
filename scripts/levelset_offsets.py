#!/usr/bin/python3
"""Where each level-set pose ends relative to its nearest training positive.

usage: scripts/levelset_offsets.py WORKDIR [LEVELSET_H5]

For every sample of WORKDIR/levelset/levelset.h5 (or the file given), prints the shake phase
(0 success, 1 collision, 2 closing, 3 linear, 4 rotational, 5 second linear), the final pose's
offset in the nearest positive's hand frame (x closing axis, y, z approach; mm; the positive's
half turn about z taken when nearer), the angle between them (degrees), the train-set error (mm)
and the cloud points inside the open hand. Then the per-phase medians. Needs python3-h5py.
"""
import sys

import h5py
import numpy as np


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    workdir = sys.argv[1]
    path = sys.argv[2] if len(sys.argv) == 3 else workdir + "/levelset/levelset.h5"
    with h5py.File(path, "r") as levelset:
        for name, group in levelset["objects"].items():
            with h5py.File(f"{workdir}/queries/{name}.h5", "r") as queries:
                positives = queries["positives/object_from_grasp"][:]
            finals = group["object_from_wrist"][:]
            nearest = group["nearest_positive"][:]
            phases = group["shake_phase"][:]
            errors = group["train_set_error_m"][:]
            in_hand = group["cloud_points_in_hand"][:] if "cloud_points_in_hand" in group else -np.ones(len(finals), int)
            half_turn = np.diag([-1.0, -1.0, 1.0, 1.0])
            rows = []
            for i in range(len(finals)):
                best = None
                for flip in (np.eye(4), half_turn):
                    offset = np.linalg.inv(positives[nearest[i]] @ flip) @ finals[i]
                    angle = np.degrees(np.arccos(np.clip((np.trace(offset[:3, :3]) - 1) / 2, -1, 1)))
                    if best is None or angle < best[1]:
                        best = (offset[:3, 3] * 1000, angle)
                rows.append((int(phases[i]), *best[0], best[1], errors[i] * 1000, int(in_hand[i])))
            rows.sort()
            print(f"{name}: {len(positives)} positives")
            print("phase   x_mm   y_mm   z_mm  angle_deg  error_mm  points_in_hand")
            for r in rows:
                print(f"{r[0]:5d} {r[1]:6.1f} {r[2]:6.1f} {r[3]:6.1f} {r[4]:10.1f} {r[5]:9.1f} {r[6]:15d}")
            table = np.array([r[:6] for r in rows])
            for phase in np.unique(table[:, 0]):
                part = np.abs(table[table[:, 0] == phase, 1:6])
                median = np.median(part, axis=0)
                print(f"phase {int(phase)}: {len(part)} samples, median |x| {median[0]:.1f} |y| {median[1]:.1f} "
                      f"|z| {median[2]:.1f} mm, angle {median[3]:.1f} deg, error {median[4]:.1f} mm")


if __name__ == "__main__":
    main()
