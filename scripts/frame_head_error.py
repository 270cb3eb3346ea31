#!/usr/bin/env python3
"""The frame head's axis error on clouds whose object axes are known.

  PYTHONPATH=build/python /usr/bin/python3 scripts/frame_head_error.py ENCODER SOURCE...

ENCODER: an encoder file (models/pretrained/vn_encoder.h5). Each SOURCE is either a render
stage's clouds file (<workdir>/render/<object>.h5: each cloud's world_from_object gives the
object's z axis) or an `ngdf perceive --reference-mesh` output folder (cloud.h5 and perceive.json:
the registered mesh's pose gives it). Prints, per source, the angle between the head's z and the
object's z for every cloud, and their median.
"""
import json
import os
import sys

import numpy as np

import ngdf


def clouds_and_axes(source):
    """(clouds, object z axes in the clouds' frame) of a clouds file or a perceive folder."""
    if os.path.isdir(source):
        data = ngdf.read(os.path.join(source, "cloud.h5"))["datasets"]
        with open(os.path.join(source, "perceive.json")) as f:
            reference = json.load(f).get("reference")
        if not reference:
            sys.exit(f"{source}/perceive.json: no reference pose (run ngdf perceive with --reference-mesh)")
        camera_from_object = np.array(reference["camera_from_object"]).reshape(4, 4)
        world_from_camera = data["cameras/world_from_camera"].reshape(-1, 4, 4)[0]
        z = (world_from_camera @ camera_from_object)[:3, 2]
        clouds = data["clouds/points"].reshape(-1, data["clouds/points"].shape[-2], 3)
        return clouds, [z] * len(clouds)
    data = ngdf.read(source)["datasets"]
    world_from_object = data["clouds/world_from_object"].reshape(-1, 4, 4)
    clouds = data["clouds/points"].reshape(len(world_from_object), -1, 3)
    return clouds, [w[:3, 2] for w in world_from_object]


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    encoder = ngdf.Encoder(argv[1])
    for source in argv[2:]:
        clouds, axes = clouds_and_axes(source)
        errors = []
        for cloud, z in zip(clouds, axes):
            points = cloud.astype(np.float32)
            frame = encoder.frame(points - points.mean(0))
            errors.append(np.degrees(np.arccos(np.clip(frame[:, 2] @ z, -1, 1))))
        print(f"{source}: {len(errors)} clouds, z error median {np.median(errors):.1f} deg, per cloud "
              + " ".join(f"{e:.1f}" for e in errors))


if __name__ == "__main__":
    main(sys.argv)
