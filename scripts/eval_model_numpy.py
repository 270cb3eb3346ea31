#!/usr/bin/python3
"""Evaluates an exported field (export/ngdf_model.h5) with numpy alone on a queries file's
validation rows, as the C++ trainer picks them, and prints the mean L1: an independent check of
the documented format (docs/formats.md, ngdf.model) for models trained with frame: object.

  /usr/bin/python3 scripts/eval_model_numpy.py WORK/export/ngdf_model.h5 WORK/queries/OBJECT.h5 [max_rows]
"""
import sys

import h5py
import numpy as np


def main(model_path, queries_path, max_rows=20000):
    m = h5py.File(model_path, "r")
    if m.attrs["frame"] != "object" or m.attrs["latent"] != "none" or m.attrs["rotation_encoding"] != "quaternion":
        sys.exit("this check covers frame: object, latent: none, rotation_encoding: quaternion")
    q = h5py.File(queries_path, "r")
    val = np.nonzero(q["queries/validation"][()])[0]
    keep = min(max_rows, len(val))
    rows = val[(np.arange(keep) * len(val)) // keep]
    pos = q["queries/positions"][()][rows].astype(np.float64)
    quat = q["queries/quaternions"][()][rows].astype(np.float64)
    w, x, y, z = quat.T
    approach = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], 1)  # R[:, 2]
    tip = pos + approach * m.attrs["tip_offset_m"]
    h = np.concatenate([tip, quat], 1).astype(np.float32).T  # the tip has the wrist's rotation
    layers = int(m["decoder/config/hidden_layers"][()])
    for l in range(layers + 1):
        h = m["decoder/lin%d.weight" % l][()] @ h + m["decoder/lin%d.bias" % l][()][:, None]
        h = np.maximum(h, 0) if l < layers else np.logaddexp(0, h)
    l1 = np.abs(h.T - q["queries/distances"][()][rows]).mean()
    print("numpy validation L1 %.9f over %d rows; the file's validation_l1 %.9f" % (l1, keep, m.attrs["validation_l1"]))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(int(a) for a in sys.argv[3:]))
