#!/usr/bin/env python3
"""How far a real capture's latent lies from the latents of rendered clouds of the same object.

  PYTHONPATH=build/python /usr/bin/python3 scripts/latent_gap.py ENCODER CAPTURE_DIR CLOUDS.h5...

ENCODER: an encoder file (models/pretrained/vn_encoder.h5); CAPTURE_DIR: an `ngdf perceive`
output folder (its cloud.h5); each CLOUDS.h5: a render stage's clouds file of the object (e.g.
with and without stages.render's sensor options). The latent is equivariant, so the comparison
uses what a turn leaves alone: each latent's Gram matrix Z Z^T of its 3-vectors, divided by its
trace (so the cloud's scale of latent does not count). Prints, per clouds file, the capture's
distance to its nearest rendered latent and the median of the rendered latents' distances to
their nearest other one (leave one out): their ratio is the gap, 1 where the capture looks like
one more render.
"""
import sys

import numpy as np

import ngdf


def gram(encoder, points):
    points = points.astype(np.float32)
    z = encoder.embed(points - points.mean(0)).astype(np.float64).reshape(-1, 3)
    g = z @ z.T
    return g / np.trace(g)


def clouds_of(path):
    data = ngdf.read(path)["datasets"]
    points = data["clouds/points"]
    return points.reshape(-1, points.shape[-2], 3)


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    encoder = ngdf.Encoder(argv[1])
    capture = gram(encoder, clouds_of(argv[2] + "/cloud.h5")[0])
    for path in argv[3:]:
        grams = np.stack([gram(encoder, c) for c in clouds_of(path)])
        flat = grams.reshape(len(grams), -1)
        to_capture = np.linalg.norm(flat - capture.reshape(1, -1), axis=1)
        pairwise = np.linalg.norm(flat[:, None, :] - flat[None, :, :], axis=2)
        np.fill_diagonal(pairwise, np.inf)
        within = np.median(pairwise.min(axis=1))
        print(f"{path}: {len(grams)} clouds; capture to its nearest render {to_capture.min():.4f} "
              f"(median to all {np.median(to_capture):.4f}); renders to their nearest other {within:.4f}; "
              f"gap {to_capture.min() / within:.2f}x")


if __name__ == "__main__":
    main(sys.argv)
