"""Trains the PointNet shipped in inst/extdata/pointnet/ (weights, metadata and this log).

As in the paper (section III-C), the network is first pre-trained on many shape classes,
then its last layer is replaced to match the reference database and it is fine-tuned with
the layers before conv5 frozen. ModelNet40 is not reachable here, so pre-training uses the
procedural CAD-like families of dcf.shapes, and the reference database is the six reference
objects of inst/extdata/objects/ (run data-raw/objects.py first).

Run from the package root, on CPU:

    /usr/bin/python3 data-raw/pointnet.py

Settings that differ from the original PointNet training, because of the CPU budget here
(2 shared cores, about 20 minutes for the whole script):

- pre-training clouds have 128 points (each epoch draws a fresh random subset of a stored
  1024-point sample, which is also an augmentation); evaluation, fine-tuning and every
  embedding use 1024 points. Before evaluation, the batch-normalisation statistics are
  re-estimated on 1024-point clouds ("precise BN"), since max-pooled features grow with the
  number of points;
- one torch thread: with other jobs on the two cores, two OpenMP threads ran several times
  slower than one;
- fine-tuning trains conv5 and the FC layers on a fixed set of augmented reference clouds,
  so the frozen part runs once per cloud (its output is cached; exact, since the frozen
  part is in eval mode). Batch normalisation of conv5 keeps its pre-trained statistics.

torch on Debian 12 uses the reference (netlib) BLAS, which makes this script several
times slower than with OpenBLAS. Installing libopenblas0 helps; so does pointing
LD_LIBRARY_PATH at the directory of an OpenBLAS libblas.so.3 for this process only.

Everything is seeded (numpy SeedSequence streams and torch.manual_seed); results are
reproducible on one machine and BLAS, and close elsewhere.
"""

import json
import math
import os
import sys
import time
import hashlib
import platform

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "inst", "python"))

from dcf import shapes, pointnet as pn  # noqa: E402

OUT = os.path.join(ROOT, "inst", "extdata", "pointnet")
OBJECTS = os.path.join(ROOT, "inst", "extdata", "objects")


def env_int(name, default):
    return int(os.environ.get(name, default))


SEED = 20240501
FAMILIES = sorted(shapes.FAMILIES)
TRAIN_PER_FAMILY = env_int("DCF_PN_TRAIN", 100)
HELDOUT_PER_FAMILY = env_int("DCF_PN_HELDOUT", 20)
N_POINTS = 1024
TRAIN_POINTS = env_int("DCF_PN_TRAIN_POINTS", 128)
EPOCHS = env_int("DCF_PN_EPOCHS", 12)
BATCH = 32
LR = 1e-3
LR_DECAY = 0.7          # per LR_STEP epochs, as the original's staircase decay
LR_STEP = 4
FT_VARIANTS = env_int("DCF_PN_FT_VARIANTS", 40)
FT_EPOCHS = env_int("DCF_PN_FT_EPOCHS", 8)
FT_LR = 1e-4
CALIBRATION = 240       # training clouds used to re-estimate BN statistics at 1024 points
THREADS = env_int("DCF_TORCH_THREADS", 1)

LOG_LINES = []


def log(msg):
    line = "[%7.1fs] %s" % (time.time() - T0, msg)
    print(line, flush=True)
    LOG_LINES.append(line)


def stream(*key):
    return np.random.default_rng(np.random.SeedSequence([SEED, *key]))


def family_set(split, per_family):
    """Clouds (M, 1024, 3), labels, for one split; every shape from its own stream."""
    clouds, labels = [], []
    for fi, fam in enumerate(FAMILIES):
        for i in range(per_family):
            rng = stream(split, fi, i)
            v, f, _ = shapes.random_shape(fam, rng)
            pts = shapes.sample_surface(v, f, N_POINTS, rng)
            pts = shapes.rotate_z(pts, rng.uniform(0, 2 * math.pi))
            clouds.append(shapes.normalize(pts))
            labels.append(fi)
    return np.asarray(clouds, dtype=np.float32), np.asarray(labels)


def subsample(clouds, n, rng):
    idx = np.argsort(rng.uniform(size=clouds.shape[:2]), axis=1)[:, :n]
    return np.take_along_axis(clouds, idx[:, :, None], axis=1)


def recalibrate_bn(model, clouds, batch=16):
    """Re-estimate every BatchNorm's running statistics on ``clouds`` (cumulative mean)."""
    bns = [m for m in model.modules() if isinstance(m, torch.nn.BatchNorm1d)]
    saved = [m.momentum for m in bns]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None
    model.eval()
    for m in bns:
        m.train()
    with torch.no_grad():
        for s in range(0, len(clouds), batch):
            model(torch.from_numpy(clouds[s:s + batch]))
    for m, mom in zip(bns, saved):
        m.momentum = mom
    model.eval()


def evaluate_retrieval(model, clouds, labels, what):
    feats = pn.embed(model, list(clouds))
    nn1 = pn.nn_retrieval_accuracy(feats, labels)
    log("%s: 1-NN leave-one-out retrieval accuracy %.3f (%d clouds)" % (what, nn1, len(labels)))
    return nn1, feats


def confusion_pairs(feats, labels, names):
    sq = (feats ** 2).sum(1)
    d2 = sq[:, None] + sq[None, :] - 2 * feats @ feats.T
    np.fill_diagonal(d2, np.inf)
    nn = labels[d2.argmin(1)]
    out = {}
    for a, b in zip(labels, nn):
        if a != b:
            key = "%s->%s" % (names[a], names[b])
            out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def pretrain(train_x, train_y, held_x, held_y):
    model = pn.build_model(len(FAMILIES), seed=SEED)
    opt = pn.make_optimizer(model.parameters(), lr=LR)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=LR_STEP, gamma=LR_DECAY)
    rng = stream(99)
    for epoch in range(EPOCHS):
        t = time.time()
        x = subsample(train_x, TRAIN_POINTS, rng)
        loss, acc = pn.train_epoch(model, opt, x, train_y, rng, batch_size=BATCH)
        sched.step()
        log("pre-train epoch %2d: loss %.3f, train accuracy %.3f (%.0f s)"
            % (epoch + 1, loss, acc, time.time() - t))
    return model


def reference_database():
    import csv
    with open(os.path.join(OBJECTS, "objects.csv"), newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r["role"] == "reference"]
    return rows


def perturb(params, rng, spread=0.1):
    out = {}
    for k, v in params.items():
        if isinstance(v, float) and k != "angle":
            out[k] = v * rng.uniform(1 - spread, 1 + spread)
        elif k == "angle":
            out[k] = v + rng.uniform(-10, 10)
        else:
            out[k] = v
    return out


def finetune_set(refs):
    """Each reference: its own mesh and FT_VARIANTS - 1 variants with parameters +-10 %."""
    clouds, labels = [], []
    for ri, row in enumerate(refs):
        params = json.loads(row["params"])
        for j in range(FT_VARIANTS):
            rng = stream(7, ri, j)
            if j == 0:
                v, f = shapes.read_mesh(os.path.join(OBJECTS, row["file"]))
            else:
                v, f = shapes.make_shape(row["family"], perturb(params, rng))
            pts = shapes.sample_surface(v, f, N_POINTS, rng)
            clouds.append(shapes.normalize(pts))
            labels.append(ri)
    clouds = np.asarray(clouds, dtype=np.float32)
    return pn.augment(clouds, stream(8)), np.asarray(labels)


FROZEN = ("input_tnet", "conv1", "conv2", "feature_tnet", "conv3", "conv4")


def frozen_part(model, x):
    """Output of the layers before conv5 (eval mode): (B, 128, N)."""
    x = x.transpose(1, 2)
    t_in = model.input_tnet(x)
    x = torch.bmm(t_in.transpose(1, 2), x)
    x = model.conv2(model.conv1(x))
    t_feat = model.feature_tnet(x)
    x = torch.bmm(t_feat.transpose(1, 2), x)
    return model.conv4(model.conv3(x)), t_feat


def finetune(model, refs):
    ft_x, ft_y = finetune_set(refs)
    n_classes = len(refs)
    torch.manual_seed(SEED + 1)
    model.fc3 = torch.nn.Linear(256, n_classes)
    model.n_classes = n_classes
    for name in FROZEN:
        for p in getattr(model, name).parameters():
            p.requires_grad_(False)
    model.eval()
    with torch.no_grad():
        cached, tf = [], []
        for s in range(0, len(ft_x), 8):
            h, t = frozen_part(model, torch.from_numpy(ft_x[s:s + 8]))
            cached.append(h)
            tf.append(t)
        cached, tf = torch.cat(cached), torch.cat(tf)
    log("fine-tune: %d reference clouds (%d classes), frozen part cached"
        % (len(ft_x), n_classes))
    params = [p for p in model.parameters() if p.requires_grad]
    opt = pn.make_optimizer(params, lr=FT_LR)
    rng = stream(9)
    head = [model.fc1, model.fc2, model.dp1, model.dp2]
    y_all = torch.from_numpy(ft_y.astype(np.int64))
    for epoch in range(FT_EPOCHS):
        t = time.time()
        model.eval()
        for m in head:
            m.train()  # conv5's BatchNorm keeps its pre-trained statistics
        order = rng.permutation(len(ft_x))
        total, correct = 0.0, 0
        for s in range(0, len(order), BATCH):
            idx = torch.from_numpy(order[s:s + BATCH])
            if len(idx) < 2:
                continue
            g = model.conv5(cached[idx]).max(dim=2).values
            logits = model.fc3(model.dp2(model.fc2(model.dp1(model.fc1(g)))))
            loss = pn.loss_fn(logits, y_all[idx], tf[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(idx)
            correct += int((logits.argmax(1) == y_all[idx]).sum())
        log("fine-tune epoch %d: loss %.3f, train accuracy %.3f (%.0f s)"
            % (epoch + 1, total / len(ft_x), correct / len(ft_x), time.time() - t))
    for p in model.parameters():
        p.requires_grad_(True)
    model.eval()
    return model


def library_pairs(model):
    """Nearest reference of each target object, and whether it is the paired one."""
    import csv
    with open(os.path.join(OBJECTS, "objects.csv"), newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    clouds = []
    for i, row in enumerate(rows):
        v, f = shapes.read_mesh(os.path.join(OBJECTS, row["file"]))
        clouds.append(shapes.normalize(shapes.sample_surface(v, f, N_POINTS, stream(5, i))))
    feats = pn.embed(model, clouds)
    names = [r["name"] for r in rows]
    refs = [i for i, r in enumerate(rows) if r["role"] == "reference"]
    result = {}
    for i, row in enumerate(rows):
        if row["role"] != "target":
            continue
        d = np.linalg.norm(feats[refs] - feats[i], axis=1)
        order = np.argsort(d)
        nearest = names[refs[order[0]]]
        result[row["name"]] = {"paper": row["paper_name"], "paired": row["reference"],
                               "nearest": nearest, "ok": nearest == row["reference"],
                               "ranking": [names[refs[j]] for j in order],
                               "distances": [round(float(d[j]), 4) for j in order]}
        log("library: %-18s (%-8s) nearest reference %-18s paired %-18s %s"
            % (row["name"], row["paper_name"], nearest, row["reference"],
               "ok" if nearest == row["reference"] else "DIFFERENT"))
    return result


def main():
    torch.set_num_threads(THREADS)
    os.makedirs(OUT, exist_ok=True)
    log("torch %s, numpy %s, python %s, %d thread(s), BLAS: %s"
        % (torch.__version__, np.__version__, platform.python_version(), THREADS,
           os.environ.get("LD_LIBRARY_PATH", "system default")))
    log("families (%d): %s" % (len(FAMILIES), ", ".join(FAMILIES)))
    train_x, train_y = family_set(1, TRAIN_PER_FAMILY)
    held_x, held_y = family_set(2, HELDOUT_PER_FAMILY)
    log("data: %d training and %d held-out shapes" % (len(train_y), len(held_y)))

    model = pretrain(train_x, train_y, held_x, held_y)
    model.eval()
    nn_raw, _ = evaluate_retrieval(model, held_x, held_y, "pre-trained, 128-point BN stats")
    calib = train_x[stream(3).permutation(len(train_x))[:CALIBRATION]]
    recalibrate_bn(model, calib)
    acc = pn.evaluate(model, held_x, held_y)
    log("pre-trained: held-out classification accuracy %.3f (1024 points)" % acc)
    nn_pre, feats = evaluate_retrieval(model, held_x, held_y, "pre-trained")
    log("pre-trained confusions (query->nearest): %s"
        % json.dumps(confusion_pairs(feats, held_y, FAMILIES)))

    refs = reference_database()
    model = finetune(model, refs)
    nn_ft, feats = evaluate_retrieval(model, held_x, held_y, "fine-tuned")
    train_feats = pn.embed(model, list(train_x))
    d2 = ((feats ** 2).sum(1)[:, None] + (train_feats ** 2).sum(1)[None, :]
          - 2 * feats @ train_feats.T)
    nn_gallery = float(np.mean(train_y[d2.argmin(1)] == held_y))
    log("fine-tuned: 1-NN retrieval of held-out shapes in the training set %.3f"
        % nn_gallery)
    per_family = {FAMILIES[fi]: float(np.mean(train_y[d2.argmin(1)][held_y == fi] == fi))
                  for fi in range(len(FAMILIES))}
    log("fine-tuned: per family %s" % json.dumps(per_family))
    log("fine-tuned confusions (query->nearest): %s"
        % json.dumps(confusion_pairs(feats, held_y, FAMILIES)))
    pairs = library_pairs(model)

    path = os.path.join(OUT, "pointnet.pt")
    meta = {
        "format": "dcf-pointnet-1",
        "classes": [r["label"] for r in refs],
        "reference_objects": [r["name"] for r in refs],
        "pretrain_families": FAMILIES,
        "points": N_POINTS,
        "storage": "float16 state dict, loaded as float32",
        "seed": SEED,
        "settings": {"train_per_family": TRAIN_PER_FAMILY, "epochs": EPOCHS,
                     "train_points": TRAIN_POINTS, "batch": BATCH, "lr": LR,
                     "lr_decay": LR_DECAY, "lr_step": LR_STEP,
                     "finetune_variants": FT_VARIANTS, "finetune_epochs": FT_EPOCHS,
                     "finetune_lr": FT_LR, "frozen": list(FROZEN)},
        "metrics": {"pretrain_heldout_accuracy": acc,
                    "pretrain_heldout_1nn": nn_pre,
                    "pretrain_heldout_1nn_before_bn_recalibration": nn_raw,
                    "finetuned_heldout_1nn": nn_ft,
                    "finetuned_heldout_to_train_1nn": nn_gallery,
                    "heldout_shapes": int(len(held_y)),
                    "library_pairs_ok": sum(p["ok"] for p in pairs.values()),
                    "library_targets": len(pairs)},
    }
    pn.save_model(model, path, meta=meta, half=True)
    # Reload as shipped (float16 -> float32) and check the retrieval does not change.
    shipped, _ = pn.load_model(path)
    nn_shipped, _ = evaluate_retrieval(shipped, held_x, held_y, "shipped (float16) weights")
    meta["metrics"]["shipped_heldout_1nn"] = nn_shipped
    with open(path, "rb") as fh:
        digest = hashlib.sha256(fh.read()).hexdigest()
    meta["sha256"] = digest
    meta["model_id"] = "pointnet-dcf-1-" + digest[:12]
    meta["library"] = pairs
    with open(os.path.join(OUT, "pointnet.json"), "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=2)
    log("saved %s (%.1f MB), model id %s" % (os.path.relpath(path, ROOT),
                                             os.path.getsize(path) / 1e6, meta["model_id"]))
    with open(os.path.join(OUT, "pointnet-train.log"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(LOG_LINES) + "\n")


T0 = time.time()

if __name__ == "__main__":
    main()
