#!/usr/bin/env python3
"""How many directions a workdir's cached shape latents span, and how stable their principal
direction is across an object's clouds (in the object's axes). Needs numpy and h5py
(Debian: python3-numpy python3-h5py).
  scripts/latent_axes.py WORKDIR"""
import glob
import os
import sys

import h5py
import numpy as np

if len(sys.argv) != 2:
    sys.exit(__doc__)
workdir = sys.argv[1]
for path in sorted(glob.glob(os.path.join(workdir, "embed", "*.h5"))):
    stem = os.path.basename(path)
    latents = h5py.File(path, "r")["latents"][:].reshape(-1, 256, 3)
    world_from_object = h5py.File(os.path.join(workdir, "render", stem), "r")["clouds/world_from_object"][:]
    fractions, axes = [], []
    for latent, pose in zip(latents, world_from_object):
        in_object = latent @ pose[:3, :3]  # each 3-vector turned into the object's axes
        values, vectors = np.linalg.eigh(in_object.T @ in_object)
        fractions.append(values[::-1] / values.sum())
        axis = vectors[:, -1]
        axes.append(axis if (in_object @ axis).sum() >= 0 else -axis)
    axes = np.array(axes)
    mean = axes.mean(0) / np.linalg.norm(axes.mean(0))
    spread = np.degrees(np.arccos(np.clip(axes @ mean, -1, 1)))
    print(f"{stem}: {len(latents)} clouds, eigenvalue fractions {np.array(fractions).mean(0)}, "
          f"principal direction spread (deg) median {np.median(spread):.1f}, 90% {np.percentile(spread, 90):.1f}")
