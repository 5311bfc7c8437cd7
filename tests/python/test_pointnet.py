"""Tests of dcf.pointnet: the original architecture, determinism, training utilities, and
retrieval quality of the shipped weights on held-out procedural shapes.

Run from the package root:  PYTHONPATH=inst/python /usr/bin/python3 -m pytest tests/python
"""

import csv
import json
import math
import os
import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from dcf import pointnet as pn, shapes  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WEIGHTS = os.path.join(ROOT, "inst", "extdata", "pointnet", "pointnet.pt")
OBJECTS = os.path.join(ROOT, "inst", "extdata", "objects")

torch.set_num_threads(1)


def clouds(n_clouds, n_points=64, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_clouds, n_points, 3)).astype(np.float32)


def test_network_shapes_and_global_feature_size():
    model = pn.build_model(5, seed=1)
    model.eval()
    logits, glob, t_feat = model(torch.from_numpy(clouds(4)))
    assert logits.shape == (4, 5)
    assert glob.shape == (4, pn.GLOBAL_FEATURES) and pn.GLOBAL_FEATURES == 1024
    assert t_feat.shape == (4, 64, 64)
    assert (glob >= 0).all()  # ReLU after conv5, before the max-pool, as in the original


def test_architecture_follows_the_original():
    model = pn.build_model(3, seed=1)
    convs = [(m.in_channels, m.out_channels) for m in
             (model.conv1[0], model.conv2[0], model.conv3[0], model.conv4[0], model.conv5[0])]
    assert convs == [(3, 64), (64, 64), (64, 64), (64, 128), (128, 1024)]
    for block in (model.conv1, model.conv2, model.conv3, model.conv4, model.conv5,
                  model.fc1, model.fc2):
        assert isinstance(block[1], torch.nn.BatchNorm1d)
        assert isinstance(block[2], torch.nn.ReLU)
    assert (model.fc1[0].out_features, model.fc2[0].out_features) == (512, 256)
    assert model.dp1.p == pytest.approx(0.3) and model.dp2.p == pytest.approx(0.3)
    for tnet, k in ((model.input_tnet, 3), (model.feature_tnet, 64)):
        chans = [c[0].out_channels for c in tnet.convs]
        assert chans == [64, 128, 1024]
        assert [f[0].out_features for f in tnet.fcs] == [512, 256]
        assert tnet.out.out_features == k * k


def test_tnets_start_as_the_identity():
    model = pn.build_model(3, seed=2)
    model.eval()
    x = torch.from_numpy(clouds(3)).transpose(1, 2)
    t = model.input_tnet(x)
    assert torch.allclose(t, torch.eye(3).expand(3, 3, 3))
    feats = torch.randn(3, 64, 50)
    assert torch.allclose(model.feature_tnet(feats), torch.eye(64).expand(3, 64, 64))


def test_loss_is_cross_entropy_plus_the_transform_regularizer():
    q, _ = torch.linalg.qr(torch.randn(2, 64, 64))
    assert float(pn.regularizer(q)) == pytest.approx(0.0, abs=1e-8)
    a = 2 * torch.eye(64).expand(2, 64, 64)
    assert float(pn.regularizer(a)) == pytest.approx(64 * 9.0)  # (4 - 1)^2 on 64 entries
    logits = torch.tensor([[2.0, 0.0], [0.0, 1.0]])
    y = torch.tensor([0, 1])
    ce = torch.nn.functional.cross_entropy(logits, y)
    assert float(pn.loss_fn(logits, y, a)) == pytest.approx(float(ce) + 0.001 * 576.0)


def test_embedding_is_deterministic_and_independent_of_the_batch():
    model = pn.build_model(4, seed=3)
    x = clouds(6, 128, seed=4)
    a = pn.embed(model, list(x))
    b = pn.embed(model, list(x))
    np.testing.assert_array_equal(a, b)
    single = np.vstack([pn.embed(model, c) for c in x])
    np.testing.assert_allclose(single, a, rtol=1e-5, atol=1e-6)
    assert a.dtype == np.float64 and a.shape == (6, 1024)
    # Clouds of different sizes in one call.
    mixed = pn.embed(model, [x[0], x[1][:100]])
    np.testing.assert_allclose(mixed[0], a[0], rtol=1e-5, atol=1e-6)


def test_embedding_is_invariant_to_the_order_of_points():
    model = pn.build_model(4, seed=3)
    x = clouds(1, 200, seed=5)[0]
    perm = np.random.default_rng(1).permutation(200)
    np.testing.assert_allclose(pn.embed(model, x[perm]), pn.embed(model, x), rtol=1e-5,
                               atol=1e-6)


def test_augment_rotates_about_the_up_axis_and_clips_jitter():
    x = clouds(5, 100, seed=6)
    rng = np.random.default_rng(0)
    rot = pn.augment(x, rng, sigma=0.0)
    np.testing.assert_allclose(rot[..., 2], x[..., 2], atol=1e-6)
    np.testing.assert_allclose(np.hypot(rot[..., 0], rot[..., 1]),
                               np.hypot(x[..., 0], x[..., 1]), rtol=1e-5, atol=1e-6)
    assert not np.allclose(rot, x)
    jit = pn.augment(x, np.random.default_rng(0), sigma=1.0, clip=0.05)
    # Same rotations (same stream), so the difference is the clipped jitter.
    assert np.abs(jit - rot).max() <= 0.05 + 1e-6


def test_training_step_learns_a_toy_problem():
    rng = np.random.default_rng(0)
    cubes = [shapes.sample_surface(*shapes.make_shape(
        "box", dict(length=1, width=1, height=1)), 64, rng) for _ in range(8)]
    rods = [shapes.sample_surface(*shapes.make_shape(
        "cylinder", dict(radius=0.05, height=1)), 64, rng) for _ in range(8)]
    x = np.asarray([shapes.normalize(c) for c in cubes + rods], dtype=np.float32)
    y = np.array([0] * 8 + [1] * 8)
    model = pn.build_model(2, seed=0)
    opt = pn.make_optimizer(model.parameters())
    first, _ = pn.train_epoch(model, opt, x, y, rng, batch_size=16)
    for _ in range(5):
        last, _ = pn.train_epoch(model, opt, x, y, rng, batch_size=16)
    assert math.isfinite(first) and last < first
    assert pn.evaluate(model, x, y) >= 0.5


def test_save_and_load_in_float16(tmp_path):
    model = pn.build_model(3, seed=7)
    model.eval()
    path = str(tmp_path / "m.pt")
    pn.save_model(model, path, meta={"classes": ["a", "b", "c"]}, half=True)
    loaded, meta = pn.load_model(path)
    assert meta == {"classes": ["a", "b", "c"]}
    assert not loaded.training
    assert all(p.dtype == torch.float32 for p in loaded.parameters())
    x = clouds(2, 100, seed=8)
    a, b = pn.embed(model, list(x)), pn.embed(loaded, list(x))
    np.testing.assert_allclose(b, a, rtol=2e-2, atol=2e-3)


class _RunsCode:
    """Unpickled, it runs code: what a weights file from elsewhere may hold."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_weights_from_elsewhere_are_read_without_running_their_code(tmp_path):
    marker = tmp_path / "ran"
    path = str(tmp_path / "evil.pt")
    torch.save({"state_dict": {}, "n_classes": 2, "meta": _RunsCode(str(marker))}, path)
    with pytest.raises(pickle.UnpicklingError):
        pn.load_model(path)
    assert not marker.exists()
    assert not pn.is_shipped_weights(path)


# ---------------------------------------------------------------------------------------
# The shipped network


@pytest.fixture(scope="module")
def shipped():
    assert os.path.exists(WEIGHTS), "run data-raw/pointnet.py to make the weights"
    return pn.load_model(WEIGHTS)


def test_shipped_weights_load_with_their_metadata(shipped):
    model, meta = shipped
    assert meta["format"] == "dcf-pointnet-1"
    assert model.n_classes == len(meta["classes"]) == 6
    with open(os.path.join(os.path.dirname(WEIGHTS), "pointnet.json")) as fh:
        assert json.load(fh)["classes"] == meta["classes"]


def test_shipped_weights_retrieve_held_out_shapes_of_the_same_family(shipped):
    # Shapes the training never saw (another seed), in random poses about the up axis.
    model, _ = shipped
    feats, labels = [], []
    for fi, family in enumerate(sorted(shapes.FAMILIES)):
        for i in range(6):
            rng = np.random.default_rng([31337, fi, i])
            v, f, _ = shapes.random_shape(family, rng)
            pts = shapes.rotate_z(shapes.sample_surface(v, f, 1024, rng),
                                  rng.uniform(0, 2 * math.pi))
            feats.append(shapes.normalize(pts))
            labels.append(fi)
    emb = pn.embed(model, feats)
    assert pn.nn_retrieval_accuracy(emb, labels) >= 0.9


def test_each_target_of_the_library_is_nearest_to_its_paired_reference(shipped):
    model, _ = shipped
    with open(os.path.join(OBJECTS, "objects.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    clouds_ = [shapes.sample_mesh(os.path.join(OBJECTS, r["file"]), 1024, 100 + i)
               for i, r in enumerate(rows)]
    emb = pn.embed(model, clouds_)
    refs = [i for i, r in enumerate(rows) if r["role"] == "reference"]
    nearest = {}
    for i, r in enumerate(rows):
        if r["role"] == "target":
            d = np.linalg.norm(emb[refs] - emb[i], axis=1)
            nearest[r["name"]] = rows[refs[int(np.argmin(d))]]["name"]
    expected = {r["name"]: r["reference"] for r in rows if r["role"] == "target"}
    assert len(expected) == 10
    # P1 / P2 (flange_hub / ring_thick) is the paper's poor pair: it may differ.
    for name, ref in expected.items():
        if name != "flange_hub":
            assert nearest[name] == ref, name


def test_the_shipped_weights_are_known_as_dcf_own():
    assert pn.is_shipped_weights(WEIGHTS)
