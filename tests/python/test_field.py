"""The ngdf Python module against the C++ planner's values (tests/tools/field_probe.cc).

  PYTHONPATH=BUILD/python /usr/bin/python3 tests/python/test_field.py BUILD
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import ngdf

BUILD = sys.argv.pop(1) if len(sys.argv) > 1 else "build"


def probe_cloud():
    i = np.arange(64, dtype=np.float32)
    return np.stack([0.05 * np.cos(i), 0.05 * np.sin(np.float32(1.3) * i), 0.08 * np.cos(np.float32(0.7) * i)], 1)


def written_by_probe(write, evaluate, name):
    """A temporary folder, the file `field_probe WRITE` makes in it, and `field_probe EVALUATE`'s JSON of it."""
    folder = tempfile.TemporaryDirectory()
    path = os.path.join(folder.name, name)
    probe = os.path.join(BUILD, "tests", "field_probe")
    subprocess.run([probe, write, path], check=True)
    reference = json.loads(subprocess.run([probe, evaluate, path], check=True, capture_output=True, text=True).stdout)
    return folder, path, reference


class FieldTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir, cls.model, cls.reference = written_by_probe("write", "eval", "model.h5")

    def test_info(self):
        field = ngdf.Field(self.model)
        self.assertEqual(field.info["frame"], "cloud")
        self.assertEqual(field.info["latent"], "cached")
        self.assertTrue(field.info["has_encoder"])
        self.assertEqual(field.info["latent_dim"], 12)

    def test_embed_distances_and_gradients_match_the_planner(self):
        field = ngdf.Field(self.model)
        latent = field.embed(probe_cloud())
        np.testing.assert_allclose(latent, self.reference["latent"], rtol=1e-5, atol=1e-6)
        poses = np.array(self.reference["poses"]).reshape(-1, 4, 4)
        distances, gradients = field.distances_and_gradients(poses, latent)
        np.testing.assert_allclose(distances, self.reference["distances"], rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(gradients, self.reference["gradients"], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(field.distances(poses, latent), distances)

    def test_an_ensemble_of_one_field_twice_is_that_field(self):
        one, two = ngdf.Field(self.model), ngdf.Field([self.model, self.model])
        poses = np.array(self.reference["poses"]).reshape(-1, 4, 4)
        latent = one.embed(probe_cloud())
        self.assertEqual(two.info["members"], 2)
        np.testing.assert_allclose(two.distances(poses, latent), one.distances(poses, latent), rtol=1e-6)

    def test_bad_input_names_the_problem(self):
        field = ngdf.Field(self.model)
        with self.assertRaisesRegex(ValueError, r"\(n, 4, 4\)"):
            field.distances(np.zeros((3, 3)))
        with self.assertRaisesRegex(ValueError, "the latent has 2 values"):
            field.distances(np.tile(np.eye(4), (1, 1, 1)), np.zeros(2, np.float32))
        with self.assertRaisesRegex(ValueError, "no such model file"):
            ngdf.Field(os.path.join(self.dir.name, "absent.h5"))

    def test_nan_inf_and_empty_inputs_raise_value_error(self):
        field = ngdf.Field(self.model)
        latent = np.zeros(field.info["latent_dim"], np.float32)
        with self.assertRaisesRegex(ValueError, "the cloud is empty"):
            field.embed(np.zeros((0, 3), np.float32))
        cloud = np.zeros((40, 3), np.float32)
        cloud[7, 1] = np.nan
        with self.assertRaisesRegex(ValueError, "point 7 is not finite"):
            field.embed(cloud)
        cloud[7, 1] = np.inf
        with self.assertRaisesRegex(ValueError, "point 7 is not finite"):
            field.embed(cloud)
        pose = np.tile(np.eye(4), (2, 1, 1))
        pose[1, 0, 3] = np.nan
        with self.assertRaisesRegex(ValueError, "pose 1 is not a rigid transform"):
            field.distances(pose, latent)
        pose[1, 0, 3] = 0
        pose[1, :3, :3] *= 1000
        with self.assertRaisesRegex(ValueError, "pose 1 is not a rigid transform"):
            field.distances_and_gradients(pose, latent)
        latent[3] = np.nan
        with self.assertRaisesRegex(ValueError, "the latent's value 3 is not finite"):
            field.distances(np.tile(np.eye(4), (1, 1, 1)), latent)


def probe_box():
    """The obstacle of field_probe plan: a 6 cm box, vertex k at (+-0.03 by bits 0, 1, 2 of k)."""
    vertices = np.array([[0.03 if k & 1 else -0.03, 0.03 if k & 2 else -0.03, 0.03 if k & 4 else -0.03]
                         for k in range(8)])
    faces = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                      [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return vertices, faces


class PlanTest(unittest.TestCase):
    """ngdf.plan against the C++ planner (field_probe plan) on the same cloud, box and options."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.model = os.path.join(cls.dir.name, "model.h5")
        probe = os.path.join(BUILD, "tests", "field_probe")
        subprocess.run([probe, "write", cls.model], check=True)
        cls.reference = json.loads(subprocess.run([probe, "plan", cls.model], check=True, capture_output=True,
                                                  text=True).stdout)
        # The probe cloud at (0.5, 0, 0.5) as the C++ side computed it (numpy's float32 cosine may
        # differ from the C library's in the last bit).
        cls.cloud = np.array(cls.reference["cloud"]).reshape(-1, 3)
        np.testing.assert_allclose(cls.cloud, probe_cloud() + np.array([0.5, 0.0, 0.5]), atol=1e-6)
        cls.box_pose = np.eye(4)
        cls.box_pose[:3, 3] = [0.5, 0.0, 0.38]

    def test_plan_from_a_numpy_cloud_matches_the_cpp_planner(self):
        field = ngdf.Field(self.model)
        plan = ngdf.plan(field, self.cloud, options={"iterations": 40}, mesh=probe_box(),
                         base_from_object=self.box_pose)
        self.assertEqual(plan["status"], self.reference["status"])
        self.assertEqual(plan["trajectory"].shape, (30, 9))
        np.testing.assert_array_equal(plan["trajectory"].ravel(), np.array(self.reference["trajectory"]))
        np.testing.assert_array_equal(plan["final_grasp"].ravel(), np.array(self.reference["final_grasp"]))
        self.assertEqual(plan["field_distance"], self.reference["field_distance"])
        self.assertEqual(plan["min_clearance"], self.reference["min_clearance"])
        # A status that is not success says why, and ok agrees with it.
        self.assertEqual(plan["ok"], plan["status"] == "success")
        if not plan["ok"]:
            self.assertTrue(plan["message"])
        self.assertGreater(plan["seconds"]["total"], 0)
        # The planner's own threshold decides the status: with it above the plan's distance the
        # same plan is a success (the box is far from the path of this start).
        loose = ngdf.plan(field, self.cloud, options={"iterations": 40, "max_field_distance_m": 10.0},
                          mesh=probe_box(), base_from_object=self.box_pose)
        np.testing.assert_array_equal(loose["trajectory"], plan["trajectory"])
        self.assertEqual(loose["status"], "success" if loose["min_clearance"] >= -0.01 else "in_collision")

    def test_bad_plan_input_raises_value_error_naming_it(self):
        field = ngdf.Field(self.model)
        with self.assertRaisesRegex(ValueError, "unknown key 'iteration'"):
            ngdf.plan(field, self.cloud, options={"iteration": 3})
        with self.assertRaisesRegex(ValueError, r"options\['iterations'\] must be an integer"):
            ngdf.plan(field, self.cloud, options={"iterations": 2.5})
        with self.assertRaisesRegex(ValueError, "options.max_field_distance_m must be positive"):
            ngdf.plan(field, self.cloud, options={"max_field_distance_m": 0.0})
        with self.assertRaisesRegex(ValueError, r"\(N, 3\)"):
            ngdf.plan(field, np.zeros((4, 2)))
        cloud = self.cloud.copy()
        cloud[5, 2] = np.nan
        with self.assertRaisesRegex(ValueError, "point 5 is not finite"):
            ngdf.plan(field, cloud)
        with self.assertRaisesRegex(ValueError, "start must be 9 joint values"):
            ngdf.plan(field, self.cloud, start=np.zeros(7))
        with self.assertRaisesRegex(ValueError, "a mesh needs base_from_object"):
            ngdf.plan(field, self.cloud, mesh=probe_box())
        with self.assertRaisesRegex(ValueError, "is not one of"):
            ngdf.plan(field, self.cloud, planner="o2")
        plan = ngdf.plan(field, self.cloud, planner="o1", options={"iterations": 5})
        self.assertEqual(plan["status"], "no_ik")
        self.assertEqual(plan["message"], "the problem has no known grasps")


class EncoderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir, cls.path, cls.reference = written_by_probe("write-encoder", "eval-encoder", "encoder.h5")

    def test_embed_and_occupancy_match_the_cpp_encoder(self):
        encoder = ngdf.Encoder(self.path)
        self.assertEqual(encoder.info["latent_dim"], 12)
        cloud = probe_cloud()
        latent = encoder.embed(cloud)
        np.testing.assert_allclose(latent, self.reference["latent"], rtol=1e-5, atol=1e-6)
        logits = encoder.occupancy(latent, cloud[:16])
        np.testing.assert_allclose(logits, self.reference["logits"], rtol=1e-5, atol=1e-6)

    def test_the_latent_of_a_turned_cloud_is_the_turned_latent(self):
        encoder = ngdf.Encoder(self.path)
        c, s = np.cos(0.7), np.sin(0.7)
        turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float32)
        cloud = probe_cloud()
        latent = encoder.embed(cloud).reshape(-1, 3)
        turned = encoder.embed(cloud @ turn.T).reshape(-1, 3)
        np.testing.assert_allclose(turned, latent @ turn.T, atol=1e-5)

    def test_the_frame_head_gives_a_rotation_that_turns_with_the_cloud(self):
        path = os.path.join(self.dir.name, "encoder_frame.h5")
        subprocess.run([os.path.join(BUILD, "tests", "field_probe"), "write-encoder-frame", path], check=True)
        encoder = ngdf.Encoder(path)
        self.assertTrue(encoder.info["frame_head"])
        cloud = probe_cloud()
        frame = encoder.frame(cloud)
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-9)
        self.assertAlmostEqual(np.linalg.det(frame), 1.0, places=9)
        c, s = np.cos(1.1), np.sin(1.1)
        turn = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        np.testing.assert_allclose(encoder.frame((cloud @ turn.T).astype(np.float32)), turn @ frame, atol=1e-4)

    def test_bad_input_raises_value_error(self):
        encoder = ngdf.Encoder(self.path)
        with self.assertRaisesRegex(ValueError, "no points"):
            encoder.embed(np.zeros((0, 3), np.float32))
        with self.assertRaisesRegex(ValueError, "the latent has 2 values"):
            encoder.occupancy(np.zeros(2, np.float32), probe_cloud())
        with self.assertRaisesRegex(ValueError, "no such encoder file"):
            ngdf.Encoder(os.path.join(self.dir.name, "absent.h5"))
        with self.assertRaisesRegex(ValueError, "trained without a frame head"):
            encoder.frame(probe_cloud())


class ShippedEncoderTest(unittest.TestCase):
    """models/pretrained/vn_encoder.h5 on a shape it never saw: a closed can turned at random."""

    def test_it_loads_and_reads_a_cans_axis_and_inside(self):
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models", "pretrained",
                            "vn_encoder.h5")
        encoder = ngdf.Encoder(path)
        self.assertEqual(encoder.info["latent_dim"], 384)
        self.assertTrue(encoder.info["frame_head"])
        self.assertEqual(len(encoder.info["held_out_objects"]), 12)
        rng = np.random.default_rng(0)
        n = 1500
        angle = rng.uniform(0, 2 * np.pi, n)
        side = rng.uniform(0, 1, n) < 0.8
        z = np.where(side, rng.uniform(0, 0.2, n), np.where(rng.uniform(0, 1, n) < 0.5, 0.0, 0.2))
        radius = np.where(side, 0.035, 0.035 * np.sqrt(rng.uniform(0, 1, n)))
        can = np.stack([radius * np.cos(angle), radius * np.sin(angle), z], 1)
        for _ in range(3):
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            turn = q * np.sign(np.linalg.det(q))
            cloud = (can @ turn.T).astype(np.float32)
            cloud -= cloud.mean(0)
            # The axis within the encoder's 10 deg goal (2.8 deg measured on 2026-12-25).
            frame = encoder.frame(cloud)
            self.assertGreater(abs(frame[:, 2] @ turn[:, 2]), np.cos(np.radians(10)))
            logits = encoder.occupancy(encoder.embed(cloud), np.array([[0, 0, 0], [0.2, 0, 0]], np.float32))
            self.assertGreater(logits[0], 0)  # the centre is inside
            self.assertLess(logits[1], 0)  # 0.2 m out is not


class FrameTest(unittest.TestCase):
    """Field.frame_of and ngdf.revolution_axes against the planner's ObserveForPlanning (field_probe frames)."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        probe = os.path.join(BUILD, "tests", "field_probe")
        cls.models, cls.reference = {}, {}
        for axes, command in (("world", "write"), ("revolution", "write-revolution")):
            cls.models[axes] = os.path.join(cls.dir.name, axes + ".h5")
            subprocess.run([probe, command, cls.models[axes]], check=True)
            cls.reference[axes] = json.loads(subprocess.run([probe, "frames", cls.models[axes]], check=True,
                                                            capture_output=True, text=True).stdout)

    def test_frames_match_the_cpp_planner(self):
        for axes, reference in self.reference.items():
            cloud = np.array(reference["cloud"]).reshape(-1, 3)
            field = ngdf.Field(self.models[axes])
            self.assertEqual(field.info["cloud_axes"], axes)
            frame = field.frame_of(cloud)
            np.testing.assert_allclose(frame["network_from_base"].ravel(), reference["network_from_base"], rtol=0,
                                       atol=1e-9)
            np.testing.assert_allclose(frame["latent"], reference["latent"], rtol=0, atol=1e-9)
            rotation = frame["network_from_base"][:3, :3]
            np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
            self.assertAlmostEqual(np.linalg.det(rotation), 1.0, places=9)
            # The frame's origin is the cloud's mean: it maps there to zero.
            np.testing.assert_allclose(frame["network_from_base"] @ np.append(cloud.mean(0), 1), [0, 0, 0, 1],
                                       atol=1e-6)
            axes_now = ngdf.revolution_axes(cloud)
            np.testing.assert_allclose(axes_now.ravel(), reference["revolution_axes"], rtol=0, atol=1e-9)
        # The world-axes field only moves the origin; the revolution field turns by the fitted axes.
        world = ngdf.Field(self.models["world"]).frame_of(np.array(self.reference["world"]["cloud"]).reshape(-1, 3))
        np.testing.assert_allclose(world["network_from_base"][:3, :3], np.eye(3), atol=1e-12)
        self.assertFalse(np.allclose(np.array(self.reference["revolution"]["network_from_base"]).reshape(4, 4)[:3, :3],
                                     np.eye(3), atol=1e-3))

    def test_bad_frame_input_raises_value_error(self):
        field = ngdf.Field(self.models["revolution"])
        with self.assertRaisesRegex(ValueError, "frame_of: cloud must be an"):
            field.frame_of(np.zeros((0, 3)))
        cloud = np.array(self.reference["revolution"]["cloud"]).reshape(-1, 3)
        cloud[5, 1] = np.nan
        with self.assertRaisesRegex(ValueError, "cloud point 5 is not finite"):
            field.frame_of(cloud)
        with self.assertRaisesRegex(ValueError, "revolution_axes: cloud point 5 is not finite"):
            ngdf.revolution_axes(cloud)
        with self.assertRaisesRegex(ValueError, r"base_from_object must be a \(4, 4\) array"):
            field.frame_of(np.ones((8, 3)), base_from_object=np.eye(3))


def synthetic_capture():
    """A depth image (480, 640) in metres of a 5 cm ball resting on a table seen at 45 degrees, and its K."""
    fx, cx, cy = 600.0, 320.0, 240.0
    v, u = np.mgrid[0:480, 0:640].astype(np.float64)
    rays = np.stack([(u - cx) / fx, (v - cy) / fx, np.ones_like(u)], -1)  # z = 1
    normal = np.array([0.0, -np.sqrt(0.5), -np.sqrt(0.5)])                # toward the camera and up
    on_table = np.array([0.0, 0.0, 0.7])
    depth = (on_table @ normal) / (rays @ normal)
    centre, radius = on_table + 0.05 * normal, 0.05
    b = rays @ centre
    disc = b ** 2 - (rays ** 2).sum(-1) * (centre @ centre - radius ** 2)
    hit = disc > 0
    ball = (b - np.sqrt(np.where(hit, disc, 0))) / (rays ** 2).sum(-1)
    depth = np.where(hit & (ball < depth), ball, depth).astype(np.float32)
    return depth, np.array([[fx, 0, cx], [0, fx, cy], [0, 0, 1]])


def read_binary_pcd(path):
    with open(path, "rb") as f:
        data = f.read()
    header_end = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    fields = [line.split()[1:] for line in data[:header_end].decode().splitlines() if line.startswith("FIELDS")][0]
    return np.frombuffer(data[header_end:], np.float32).reshape(-1, len(fields))[:, :3]


class ReadTest(unittest.TestCase):
    """ngdf.read: a file of any schema as numpy, in its stored types."""

    def test_read_gives_every_dataset_and_attribute_in_its_stored_type(self):
        d = tempfile.TemporaryDirectory()
        self.addCleanup(d.cleanup)
        model = os.path.join(d.name, "model.h5")
        subprocess.run([os.path.join(BUILD, "tests", "field_probe"), "write", model], check=True)
        read = ngdf.read(model)
        field = ngdf.Field(model)
        self.assertEqual(read["schema"], "ngdf.model")
        self.assertEqual(read["skipped"], [])
        datasets, root = read["datasets"], read["attributes"]["/"]
        self.assertEqual(datasets["control_points"].dtype, np.float64)
        self.assertEqual(datasets["control_points"].shape, (6, 3))
        self.assertEqual(datasets["decoder/lin0.weight"].dtype, np.float32)
        self.assertEqual(datasets["decoder/lin0.weight"].shape, (32, 21))
        self.assertEqual(datasets["decoder/config/hidden_width"].shape, ())
        self.assertEqual(int(datasets["decoder/config/hidden_width"]), 32)
        self.assertEqual(datasets["decoder/config/weight_norm_layers"].shape, (0,))
        self.assertIsInstance(datasets["decoder/config/output_activation"], str)
        self.assertEqual(root["tip_offset_m"], field.info["tip_offset_m"])
        self.assertEqual(root["latent_dim"], 12)
        self.assertEqual(root["cloud_axes"], "world")
        try:
            import h5py  # not a dependency: where it is installed, every value is compared with it
        except ImportError:
            return
        with h5py.File(model) as f:
            names = []
            f.visititems(lambda name, o: names.append(name) if isinstance(o, h5py.Dataset) else None)
            self.assertEqual(sorted(names), sorted(datasets))
            for name in names:
                if f[name].dtype.kind == "O":
                    self.assertEqual(f[name][()].decode(), datasets[name])
                else:
                    self.assertEqual(f[name].dtype, datasets[name].dtype, name)
                    np.testing.assert_array_equal(f[name][()], datasets[name], name)

    def test_bad_read_input_raises_value_error_naming_the_file(self):
        with tempfile.TemporaryDirectory() as d:
            with self.assertRaisesRegex(ValueError, "missing.h5: no such file"):
                ngdf.read(os.path.join(d, "missing.h5"))
            text = os.path.join(d, "text.h5")
            with open(text, "w") as f:
                f.write("not hdf5")
            with self.assertRaisesRegex(ValueError, "text.h5"):
                ngdf.read(text)


class PerceiveTest(unittest.TestCase):
    """ngdf.perceive against ngdf perceive on the same depth image, then a plan from what it saw."""

    def test_perceive_matches_the_cli_and_plans_from_a_depth_image(self):
        depth, K = synthetic_capture()
        seen = ngdf.perceive(depth, K)
        with tempfile.TemporaryDirectory() as d:
            np.save(os.path.join(d, "ball_depth.npy"), depth)
            with open(os.path.join(d, "ball_camera.json"), "w") as f:
                json.dump({"intrinsics_matrix": K.tolist(), "depth_shape": [480, 640], "depth_units": "metres"}, f)
            subprocess.run([os.path.join(BUILD, "apps", "ngdf"), "perceive", os.path.join(d, "ball_depth.npy"),
                            "--out", os.path.join(d, "out"), "--log-level", "warning"], check=True,
                           capture_output=True)
            np.testing.assert_array_equal(seen["object_points"].astype(np.float32),
                                          read_binary_pcd(os.path.join(d, "out", "object.pcd")))
        self.assertEqual(seen["cloud"].shape, (1500, 3))
        # The ball's cloud lies on its surface: 5 cm from its centre, in the camera frame.
        camera_from_base = np.linalg.inv(seen["base_from_camera"])
        in_camera = seen["cloud"] @ camera_from_base[:3, :3].T + camera_from_base[:3, 3]
        centre = np.array([0.0, 0.0, 0.7]) + 0.05 * np.array([0.0, -np.sqrt(0.5), -np.sqrt(0.5)])
        np.testing.assert_allclose(np.linalg.norm(in_camera - centre, axis=1), 0.05, atol=0.002)
        # From the depth image to a planned grasp, with the reconstructed surface as the obstacle.
        model = os.path.join(tempfile.mkdtemp(), "model.h5")
        subprocess.run([os.path.join(BUILD, "tests", "field_probe"), "write-revolution", model], check=True)
        field = ngdf.Field(model)
        frame = field.frame_of(seen["cloud"])
        self.assertEqual(frame["latent"].shape, (12,))
        plan = ngdf.plan(field, seen["cloud"], options={"iterations": 20},
                         mesh=(seen["surface_vertices"], seen["surface_faces"]),
                         base_from_object=seen["base_from_camera"])
        self.assertEqual(plan["trajectory"].shape, (30, 9))
        self.assertIn(plan["status"], ("success", "not_converged", "in_collision", "joint_limits", "no_ik"))

    def test_bad_perceive_input_raises_value_error(self):
        depth, K = synthetic_capture()
        with self.assertRaisesRegex(ValueError, "intrinsics must be the"):
            ngdf.perceive(depth, K[:2])
        with self.assertRaisesRegex(ValueError, "unknown key 'voxel'"):
            ngdf.perceive(depth, K, options={"voxel": 0.01})
        with self.assertRaisesRegex(ValueError, "the depth array: no points between"):
            ngdf.perceive(np.zeros_like(depth), K)


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    failed = len(result.failures) + len(result.errors)
    print("%d passed, %d failed" % (result.testsRun - failed, failed))
    sys.exit(1 if failed else 0)
