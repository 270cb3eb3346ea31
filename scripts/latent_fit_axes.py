#!/usr/bin/env python3
"""How well the latent fixes the object's z axis in the network frame, for cloud_axes: latent
(principal direction) and latent_fit (a ridge readout fitted on the first 80% of the clouds, as
FitAxisReadout does): the angle of the object's z in each cloud's network frame from its mean over
the training clouds. Needs numpy and h5py (Debian: python3-numpy python3-h5py).
  scripts/latent_fit_axes.py WORKDIR"""
import glob
import os
import sys

import h5py
import numpy as np

if len(sys.argv) != 2:
    sys.exit(__doc__)
workdir = sys.argv[1]


def frame_from_z(z, points):
    """LatentAxes given z: x along the points' spread across z, signed by their third moment."""
    q = points @ (np.eye(3) - np.outer(z, z))
    x = np.linalg.eigh(q.T @ q)[1][:, 2]
    x -= z * (x @ z)
    x /= np.linalg.norm(x)
    if ((points @ x) ** 3).sum() < 0:
        x = -x
    return np.stack([x, np.cross(z, x), z], 1)


for path in sorted(glob.glob(os.path.join(workdir, "embed", "*.h5"))):
    stem = os.path.basename(path)
    latents = h5py.File(path, "r")["latents"][:].reshape(-1, 256, 3).astype(np.float64)
    clouds = h5py.File(os.path.join(workdir, "render", stem), "r")
    world_from_object = clouds["clouds/world_from_object"][:][:, :3, :3]
    points = clouds["clouds/points"][:].astype(np.float64)
    points -= points.mean(1, keepdims=True)
    n = len(latents)
    training = int(n * 0.8)
    unit = latents / np.linalg.norm(latents.reshape(n, -1), axis=1)[:, None, None]
    stacked = np.concatenate([unit[c].T for c in range(training)], 0)
    target = np.concatenate([world_from_object[c][:, 2] for c in range(training)], 0)
    readout = np.linalg.solve(stacked.T @ stacked + 1e-3 * np.eye(256), stacked.T @ target)
    for name in ["latent", "latent_fit"]:
        object_z = []
        for c in range(n):
            if name == "latent":
                z = np.linalg.eigh(latents[c].T @ latents[c])[1][:, 2]
                if z @ latents[c].sum(0) < 0:
                    z = -z
            else:
                z = unit[c].T @ readout
                z /= np.linalg.norm(z)
            object_z.append((frame_from_z(z, points[c]).T @ world_from_object[c])[:, 2])
        object_z = np.array(object_z)
        mean = object_z[:training].mean(0)
        mean /= np.linalg.norm(mean)
        angle = np.degrees(np.arccos(np.clip(object_z @ mean, -1, 1)))
        print(f"{stem}: {name}: training clouds median {np.median(angle[:training]):.1f} deg; held-out median "
              f"{np.median(angle[training:]):.1f}, 90% {np.percentile(angle[training:], 90):.1f}, max {angle[training:].max():.1f}")
