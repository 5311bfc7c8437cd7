"""PointNet classification network (Qi et al., CVPR 2017) and shape embeddings.

Follows the original TensorFlow ``pointnet_cls`` model rather than the popular PyTorch ports
(which drop the second 64-channel convolution and the last ReLU):

    input N x 3 -> input T-Net (3 x 3, initialised to identity)
    -> shared conv 64, 64 -> feature T-Net (64 x 64) -> shared conv 64, 128, 1024
    -> max-pool -> 1024-d global feature
    -> FC 512, 256 (BN, ReLU, dropout keep 0.7 after each) -> FC k.

Every convolution and hidden FC layer has batch normalisation and a ReLU. The loss is
cross-entropy plus ``0.001 * mean_b ||A A^T - I||_F^2`` on the 64 x 64 feature transform
(the TF code's ``tf.nn.l2_loss`` halves the squared norm and sums over the batch; we use the
mean, so the weight does not change with the batch size).

Embeddings are the 1024-d max-pooled global feature in eval mode (batch normalisation
uses its running statistics), so the embedding of a cloud does not depend on the rest of
the batch. Weights are saved as a state dict; float16 storage is allowed and loaded back
to float32.
"""

import json
import math
import os

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

__all__ = [
    "TNet", "PointNet", "build_model", "regularizer", "loss_fn", "save_model", "load_model",
    "embed", "predict", "augment", "train_epoch", "evaluate", "to_tensor",
]

GLOBAL_FEATURES = 1024
REG_WEIGHT = 0.001


def _conv(cin, cout):
    return nn.Sequential(nn.Conv1d(cin, cout, 1), nn.BatchNorm1d(cout), nn.ReLU(inplace=True))


def _fc(cin, cout):
    return nn.Sequential(nn.Linear(cin, cout), nn.BatchNorm1d(cout), nn.ReLU(inplace=True))


class TNet(nn.Module):
    """Predicts a k x k transform: conv 64, 128, 1024, max-pool, FC 512, 256, k * k.

    The last layer starts at zero weights and identity bias, so the transform starts as
    the identity, as in the original code.
    """

    def __init__(self, k):
        super().__init__()
        self.k = k
        self.convs = nn.Sequential(_conv(k, 64), _conv(64, 128), _conv(128, 1024))
        self.fcs = nn.Sequential(_fc(1024, 512), _fc(512, 256))
        self.out = nn.Linear(256, k * k)
        nn.init.zeros_(self.out.weight)
        with torch.no_grad():
            self.out.bias.copy_(torch.eye(k).flatten())

    def forward(self, x):  # x: (B, k, N)
        h = self.convs(x).max(dim=2).values
        return self.out(self.fcs(h)).view(-1, self.k, self.k)


class PointNet(nn.Module):
    """PointNet classifier with ``n_classes`` outputs; see the module docstring."""

    def __init__(self, n_classes, dropout=0.3):
        super().__init__()
        self.n_classes = n_classes
        self.input_tnet = TNet(3)
        self.conv1 = _conv(3, 64)
        self.conv2 = _conv(64, 64)
        self.feature_tnet = TNet(64)
        self.conv3 = _conv(64, 64)
        self.conv4 = _conv(64, 128)
        self.conv5 = _conv(128, GLOBAL_FEATURES)
        self.fc1 = _fc(GLOBAL_FEATURES, 512)
        self.dp1 = nn.Dropout(dropout)
        self.fc2 = _fc(512, 256)
        self.dp2 = nn.Dropout(dropout)
        self.fc3 = nn.Linear(256, n_classes)

    def features(self, points):
        """Global features and the feature transform of a batch ``(B, N, 3)``."""
        x = points.transpose(1, 2)  # (B, 3, N)
        t_in = self.input_tnet(x)
        x = torch.bmm(t_in.transpose(1, 2), x)  # each point p -> p @ T, as in TF
        x = self.conv2(self.conv1(x))
        t_feat = self.feature_tnet(x)
        x = torch.bmm(t_feat.transpose(1, 2), x)
        x = self.conv5(self.conv4(self.conv3(x)))
        return x.max(dim=2).values, t_feat

    def forward(self, points):
        """Logits ``(B, k)``, global features ``(B, 1024)``, feature transform."""
        g, t_feat = self.features(points)
        h = self.dp1(self.fc1(g))
        h = self.dp2(self.fc2(h))
        return self.fc3(h), g, t_feat


def build_model(n_classes, seed=None):
    """A freshly initialised PointNet; ``seed`` makes the initial weights reproducible."""
    if seed is not None:
        torch.manual_seed(int(seed))
    return PointNet(int(n_classes))


def regularizer(transform):
    """Mean over the batch of ``||A A^T - I||_F^2``."""
    k = transform.shape[1]
    eye = torch.eye(k, dtype=transform.dtype, device=transform.device)
    diff = torch.bmm(transform, transform.transpose(1, 2)) - eye
    return (diff ** 2).sum(dim=(1, 2)).mean()


def loss_fn(logits, labels, transform, reg_weight=REG_WEIGHT):
    """Cross-entropy plus the feature-transform regulariser."""
    return F.cross_entropy(logits, labels) + reg_weight * regularizer(transform)


# --------------------------------------------------------------------------------------
# Saving and loading


def save_model(model, path, meta=None, half=True):
    """Save the state dict (float16 when ``half``) with ``meta`` (classes, settings).

    Integer buffers (BatchNorm's batch counters) are kept as they are.
    """
    state = {}
    for name, value in model.state_dict().items():
        if half and value.is_floating_point():
            value = value.half()
        state[name] = value.clone()
    # The metadata as JSON text: torch 1.13's weights-only unpickler, which load_model()
    # uses on weights from elsewhere, takes no floats.
    payload = {"state_dict": state, "n_classes": model.n_classes,
               "meta": json.dumps(meta or {})}
    torch.save(payload, path)


# dcf's own weights, as installed beside this package (inst/extdata in the source tree).
SHIPPED_WEIGHTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir,
                               "extdata", "pointnet", "pointnet.pt")


def is_shipped_weights(path):
    """Whether ``path`` is the weights file installed with dcf."""
    try:
        return os.path.samefile(path, SHIPPED_WEIGHTS)
    except OSError:
        return False


def load_model(path):
    """Load a saved model in eval mode, in float32. Returns ``(model, meta)``.

    A torch file is a pickle, and unpickling runs whatever code it names: weights other than
    dcf's own are read with torch's weights-only unpickler, which takes tensors, numbers,
    strings and containers and refuses the rest (``pickle.UnpicklingError``).
    """
    payload = torch.load(path, map_location="cpu", weights_only=not is_shipped_weights(path))
    model = PointNet(int(payload["n_classes"]))
    state = {k: (v.float() if v.is_floating_point() else v)
             for k, v in payload["state_dict"].items()}
    model.load_state_dict(state)
    model.eval()
    meta = payload.get("meta", {})
    return model, json.loads(meta) if isinstance(meta, str) else meta


_CACHE = {}


def cached_model(path):
    """The model at ``path``, loaded once per process (keyed by path and file time)."""
    path = os.path.abspath(path)
    key = (path, os.path.getmtime(path))
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = load_model(path)
    return _CACHE[key]


def model_meta(path):
    """The metadata saved with a model, as a JSON string (easy to hand to R)."""
    return json.dumps(cached_model(path)[1])


# --------------------------------------------------------------------------------------
# Inference


def selftest():
    """A tiny torch computation: True when torch works in this process."""
    return bool(float(torch.ones(2).sum()) == 2.0)


def set_threads(n):
    """Number of CPU threads torch uses in this process."""
    torch.set_num_threads(int(n))
    return torch.get_num_threads()


def to_tensor(clouds):
    """A float32 tensor ``(B, N, 3)`` from one ``(N, 3)`` array or a list of them."""
    if isinstance(clouds, np.ndarray) and clouds.ndim == 2:
        clouds = [clouds]
    arrays = [np.asarray(c, dtype=np.float32) for c in clouds]
    n = {a.shape[0] for a in arrays}
    if any(a.ndim != 2 or a.shape[1] != 3 for a in arrays):
        raise ValueError("every point cloud must be an N x 3 array")
    if len(n) != 1:
        # Clouds of different sizes are embedded one at a time by embed().
        raise ValueError("clouds in one batch must have the same number of points")
    return torch.from_numpy(np.stack(arrays))


def embed(model, clouds, batch_size=1):
    """1024-d global features of point clouds, a float64 array ``(B, 1024)``.

    ``clouds``: one ``(N, 3)`` array or a list of them (they may differ in size). Runs in
    eval mode without gradients, so the result is deterministic and does not depend on
    the batch. Clouds should already be normalised (centre, unit sphere). Clouds go
    through the network ``batch_size`` at a time; on CPU one at a time was fastest (the
    activations of one cloud stay in cache): 20 ms a cloud against 125 ms in batches of
    8 with OpenBLAS, and about the same either way with the reference BLAS.
    """
    if isinstance(model, str):
        model = cached_model(model)[0]
    if isinstance(clouds, np.ndarray) and clouds.ndim == 2:
        clouds = [clouds]
    clouds = [np.asarray(c, dtype=np.float32) for c in clouds]
    model.eval()
    out = np.empty((len(clouds), GLOBAL_FEATURES), dtype=np.float64)
    sizes = np.array([c.shape[0] for c in clouds])
    with torch.no_grad():
        for n in np.unique(sizes):
            idx = np.flatnonzero(sizes == n)
            for start in range(0, len(idx), int(batch_size)):
                chunk = idx[start:start + int(batch_size)]
                g, _ = model.features(to_tensor([clouds[i] for i in chunk]))
                out[chunk] = g.double().numpy()
    return out


def predict(model, clouds):
    """Class probabilities ``(B, k)`` in eval mode."""
    if isinstance(model, str):
        model = cached_model(model)[0]
    model.eval()
    with torch.no_grad():
        logits, _, _ = model(to_tensor(clouds))
    return torch.softmax(logits, dim=1).double().numpy()


# --------------------------------------------------------------------------------------
# Training utilities


def augment(batch, rng, sigma=0.01, clip=0.05):
    """Rotate each cloud about the up (z) axis at random and add clipped Gaussian jitter.

    ``batch``: float array ``(B, N, 3)``; ``rng``: numpy Generator or RandomState.
    """
    batch = np.asarray(batch, dtype=np.float32)
    b = batch.shape[0]
    angles = rng.uniform(0.0, 2.0 * math.pi, size=b)
    c, s = np.cos(angles), np.sin(angles)
    rot = np.zeros((b, 3, 3), dtype=np.float32)
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1] = c, -s, s, c
    rot[:, 2, 2] = 1.0
    out = np.einsum("bnj,bij->bni", batch, rot)
    jitter = np.clip(sigma * rng.normal(size=out.shape), -clip, clip)
    return (out + jitter).astype(np.float32)


def make_optimizer(params, lr=1e-3):
    """Adam with the original learning rate."""
    return torch.optim.Adam(params, lr=lr)


def train_epoch(model, optimizer, clouds, labels, rng, batch_size=32, train_modules=None):
    """One epoch over ``clouds`` ``(M, N, 3)`` with labels ``(M,)``; returns mean loss, accuracy.

    Batches are shuffled by ``rng`` and augmented by :func:`augment`. ``train_modules``:
    when given, only these modules are put in training mode (the frozen ones keep their
    batch-normalisation statistics); by default the whole model trains.
    """
    order = rng.permutation(len(clouds))
    model.eval()
    for m in (train_modules if train_modules is not None else [model]):
        m.train()
    total, correct, seen = 0.0, 0, 0
    for start in range(0, len(order), batch_size):
        idx = order[start:start + batch_size]
        if len(idx) < 2:  # BatchNorm needs two samples
            continue
        x = torch.from_numpy(augment(clouds[idx], rng))
        y = torch.from_numpy(np.asarray(labels[idx], dtype=np.int64))
        optimizer.zero_grad()
        logits, _, t_feat = model(x)
        loss = loss_fn(logits, y, t_feat)
        loss.backward()
        optimizer.step()
        total += float(loss) * len(idx)
        correct += int((logits.argmax(dim=1) == y).sum())
        seen += len(idx)
    return total / seen, correct / seen


def evaluate(model, clouds, labels, batch_size=100):
    """Classification accuracy in eval mode, without augmentation."""
    model.eval()
    correct = 0
    with torch.no_grad():
        for start in range(0, len(clouds), batch_size):
            x = torch.from_numpy(np.asarray(clouds[start:start + batch_size], np.float32))
            logits, _, _ = model(x)
            pred = logits.argmax(dim=1).numpy()
            correct += int((pred == np.asarray(labels[start:start + batch_size])).sum())
    return correct / len(clouds)


def nn_retrieval_accuracy(features, labels):
    """Leave-one-out 1-nearest-neighbour accuracy with Euclidean distances."""
    features = np.asarray(features, dtype=np.float64)
    labels = np.asarray(labels)
    sq = (features ** 2).sum(axis=1)
    d2 = sq[:, None] + sq[None, :] - 2.0 * features @ features.T
    np.fill_diagonal(d2, np.inf)
    return float(np.mean(labels[d2.argmin(axis=1)] == labels))
