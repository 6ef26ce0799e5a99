#!/usr/bin/env python3
"""Train the drone identifier: MFCC sequences -> LSTM (torch, CPU) -> ONNX + metadata.

Data (both optional, at least one):

* ``--clips DIR``: labelled recordings, one sub-folder per profile name
  (``DIR/dji_mini2/*.wav``); held out by recording.
* ``--sim``: simulator renders of drone profiles (``--profiles``, default every profile in
  params/drones; ``--exclude`` leaves some out, e.g. to test the "unknown" decision).
  Each render flies a random plan of the four basic motions (hover, vertical, horizontal,
  yaw; aim_mav.sim.flight) and radiates the rotors' sound (aim_mav.sim.rotor_sound) as a
  moving source (aim_mav.sim.propagate, often in a reflecting room) to one microphone
  1.5-8 m away, with ambient and microphone noise and, sometimes, the paper's tonal
  interferers and speech. Train, calibration and test renders use disjoint seeds, so
  the held-out renders have their own trajectories, rpm jitter, distances and noise.

Augmentation (aim_mav.identify.dataset.augment): small pitch shifts, added noise at a
random level, random gain. The model (IdentifierNet): input standardisation, one LSTM
layer, the time-mean of its outputs as embedding, a linear layer to class logits.
Calibration on the held-out calibration split: a softmax temperature and a Mahalanobis
distance threshold for "unknown" (see aim_mav.identify.identifier). With ``--sim`` the
metadata also holds each profile's physics check (aim_mav.identify.bpfcheck: the clip's
rotor comb must lie in the BPF band that drone can fly at), and the share of calibration
renders passing their own profile's check is printed. Prints the held-out
confusion matrix (per window and per clip), exports ONNX (checked equal to torch within
1e-4) and the metadata JSON.

Reproducible: every random draw comes from ``--seed``; torch runs deterministic on one
thread. The shipped model (aim_mav/models/identifier.onnx) is made by::

    python tools/train_identifier.py --sim --seed 1 --out aim_mav/models/identifier.onnx
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from scipy.optimize import minimize_scalar

from aim_mav.identify.bpfcheck import BpfCheck
from aim_mav.identify.dataset import BACKGROUND, Augmentation, Clip, background_clips, load_clip_folder, split_groups, windows_of
from aim_mav.identify.features import FeatureSpec
from aim_mav.identify.identifier import METADATA_FORMAT, METADATA_VERSION, Identifier, metadata_path_for
from aim_mav.identify.evaluate import ClipResult, clip_report, confusion, expected_answer, format_confusion, identify_clips  # noqa: F401
from aim_mav.identify.simdata import other_drones, random_plan, render_sim_clip, sim_clips  # noqa: F401

MODEL_VERSION = "0.1.0"


# --------------------------------------------------------------------------------------
# Model
# --------------------------------------------------------------------------------------


class IdentifierNet(torch.nn.Module):
    """z = (x - mean) / std; h_t = LSTM(z_t); e = mean_t h_t; logits = W e + b.

    Input [shape=(batch, n_frames, n_features)]; outputs logits [batch, n_classes] and the
    embedding e [batch, hidden].
    """

    def __init__(self, n_features: int, n_classes: int, *, hidden: int, mean: np.ndarray, std: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("inv_std", torch.as_tensor(1.0 / std, dtype=torch.float32))
        self.hidden = hidden
        self.lstm = torch.nn.LSTM(n_features, hidden, batch_first=True)
        self.head = torch.nn.Linear(hidden, n_classes)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = (x - self.mean) * self.inv_std
        h0 = torch.zeros(1, x.shape[0], self.hidden, dtype=x.dtype)
        out, _ = self.lstm(z, (h0, h0))
        emb = out.mean(dim=1)
        return self.head(emb), emb


def _seed_everything(seed: int) -> None:
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)


def train_net(X: np.ndarray, y: np.ndarray, n_classes: int, *, seed: int, epochs: int = 30, hidden: int = 32,
              batch: int = 64, lr: float = 3e-3, weight_decay: float = 1e-4, log=print) -> IdentifierNet:
    """Adam on cross-entropy with class-balanced weights; a cosine learning-rate decay."""
    _seed_everything(seed)
    flat = X.reshape(-1, X.shape[-1]).astype(np.float64)
    net = IdentifierNet(X.shape[-1], n_classes, hidden=hidden, mean=flat.mean(0), std=flat.std(0) + 1e-6)
    counts = np.bincount(y, minlength=n_classes).astype(np.float64)
    weights = torch.as_tensor(counts.sum() / (n_classes * np.maximum(counts, 1.0)), dtype=torch.float32)
    loss_fn = torch.nn.CrossEntropyLoss(weight=weights)
    opt = torch.optim.Adam(net.parameters(), lr=lr, weight_decay=weight_decay)
    steps = epochs * math.ceil(len(X) / batch)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(steps, 1))
    Xt = torch.as_tensor(X, dtype=torch.float32)
    yt = torch.as_tensor(y, dtype=torch.long)
    gen = torch.Generator().manual_seed(seed)
    for epoch in range(epochs):
        net.train()
        perm = torch.randperm(len(Xt), generator=gen)
        total, correct = 0.0, 0
        for i in range(0, len(Xt), batch):
            idx = perm[i : i + batch]
            logits, _ = net(Xt[idx])
            loss = loss_fn(logits, yt[idx])
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 5.0)
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(idx)
            correct += int((logits.argmax(1) == yt[idx]).sum())
        if epoch == epochs - 1 or epoch % max(1, epochs // 5) == 0:
            log(f"  epoch {epoch + 1:3d}/{epochs}: loss {total / len(Xt):.4f}, train accuracy {correct / len(Xt):.3f}")
    net.eval()
    return net


def run_net(net: IdentifierNet, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with torch.no_grad():
        logits, emb = net(torch.as_tensor(X, dtype=torch.float32))
    return logits.numpy().astype(np.float64), emb.numpy().astype(np.float64)


# --------------------------------------------------------------------------------------
# Calibration: temperature and the "unknown" distance
# --------------------------------------------------------------------------------------


def fit_temperature(logits: np.ndarray, y: np.ndarray) -> float:
    """T minimising the negative log-likelihood of softmax(logits / T) (Guo et al. 2017)."""
    def nll(log_t: float) -> float:
        z = logits / math.exp(log_t)
        z = z - z.max(1, keepdims=True)
        return float(-(z[np.arange(len(y)), y] - np.log(np.exp(z).sum(1))).mean())

    res = minimize_scalar(nll, bounds=(math.log(0.5), math.log(50.0)), method="bounded")
    return float(math.exp(res.x))


def fit_gaussian(emb: np.ndarray, y: np.ndarray, n_classes: int, *, shrink: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Class means and the shared precision of the embeddings (Lee et al. 2018), with
    shrinkage towards a scaled identity, (1 - s) S + s tr(S)/d I, to keep it invertible."""
    means = np.stack([emb[y == c].mean(0) for c in range(n_classes)])
    centred = emb - means[y]
    cov = centred.T @ centred / len(emb)
    d = cov.shape[0]
    cov = (1 - shrink) * cov + shrink * np.trace(cov) / d * np.eye(d)
    return means, np.linalg.inv(cov)


def mahalanobis(emb: np.ndarray, means: np.ndarray, precision: np.ndarray, cls: np.ndarray) -> np.ndarray:
    diff = emb - means[cls]
    return np.sqrt(np.maximum(np.einsum("ni,ij,nj->n", diff, precision, diff), 0.0))


def calibrate(net: IdentifierNet, X_train: np.ndarray, y_train: np.ndarray, X_cal: np.ndarray, y_cal: np.ndarray,
              g_cal: np.ndarray, n_classes: int, *, quantile: float, min_confidence: float,
              background_index: int | None = None) -> dict:
    """Temperature on the calibration windows; class Gaussians on the training windows; the
    distance threshold is the ``quantile`` of the window distances of the calibration drone
    clips (each to its predicted class). A clip is judged on the median over its windows,
    so known drones fall below it more often than ``quantile`` says (robust with few clips)."""
    _, emb_tr = run_net(net, X_train)
    means, prec = fit_gaussian(emb_tr, y_train, n_classes)
    logits, emb = run_net(net, X_cal)
    temp = fit_temperature(logits, y_cal)
    d = mahalanobis(emb, means, prec, logits.argmax(1))
    drone = y_cal != background_index if background_index is not None else np.ones(len(y_cal), bool)
    threshold = float(np.quantile(d[drone], quantile))
    return {
        "temperature": temp,
        "class_means": means.tolist(),
        "precision": prec.tolist(),
        "distance_threshold": threshold,
        "min_confidence": float(min_confidence),
        "window_distance_quantiles": {q: float(np.quantile(d, float(q))) for q in ("0.5", "0.9", "0.99")},
    }


# --------------------------------------------------------------------------------------
# Export
# --------------------------------------------------------------------------------------


def export_onnx(net: IdentifierNet, spec: FeatureSpec, path: Path) -> None:
    """Export with a dynamic batch axis (opset 17, TorchScript exporter: no onnxscript needed)."""
    import warnings

    x = torch.zeros(2, spec.n_frames, spec.n_features)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            net, (x,), str(path), input_names=["mfcc"], output_names=["logits", "embedding"],
            dynamic_axes={"mfcc": {0: "batch"}, "logits": {0: "batch"}, "embedding": {0: "batch"}},
            opset_version=17, dynamo=False,
        )


def write_model(net: IdentifierNet, spec: FeatureSpec, classes: Sequence[str], calibration: dict, training: dict,
                out: Path, *, bpf_checks: dict | None = None) -> Path:
    """Write ``out`` (.onnx) and its .json metadata; returns the metadata path.

    ``bpf_checks``: class name -> :class:`aim_mav.identify.bpfcheck.BpfCheck` of its drone
    profile (the physics check of the identifier), for the classes that have one.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    export_onnx(net, spec, out)
    meta = {
        "format": METADATA_FORMAT,
        "format_version": METADATA_VERSION,
        "model_version": MODEL_VERSION,
        "onnx": out.name,
        "onnx_sha256": hashlib.sha256(out.read_bytes()).hexdigest(),
        "classes": list(classes),
        "features": spec.to_dict(),
        "architecture": {"type": "lstm", "hidden": net.hidden, "pooling": "time-mean"},
        "calibration": calibration,
        "training": training,
    }
    if bpf_checks:
        meta["bpf_check"] = {k: v.to_dict() for k, v in sorted(bpf_checks.items()) if k in classes}
    meta_path = metadata_path_for(out)
    meta_path.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return meta_path


def max_onnx_torch_difference(net: IdentifierNet, model_path: Path, X: np.ndarray) -> float:
    """Largest |ONNX - torch| over logits and embeddings of the same features."""
    ident = Identifier.load(model_path)
    lo, eo = ident.run_features(X)
    lt, et = run_net(net, X)
    return float(max(np.abs(lo - lt).max(), np.abs(eo - et).max()))


# --------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------
# The whole run
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrainResult:
    net: IdentifierNet
    identifier: Identifier
    classes: tuple[str, ...]
    test_results: list[ClipResult]
    test_accuracy: float          # share of held-out clips answered as expected (background -> unknown)
    onnx_torch_max_diff: float
    meta_path: Path


def train_and_export(
    train_clips: Sequence[Clip],
    cal_clips: Sequence[Clip],
    test_clips: Sequence[Clip],
    *,
    out: Path,
    spec: FeatureSpec,
    seed: int,
    epochs: int,
    hidden: int,
    copies: int,
    quantile: float = 0.99,
    min_confidence: float = 0.5,
    aug: Augmentation = Augmentation(),
    sources: dict | None = None,
    bpf_checks: dict | None = None,
    log=print,
) -> TrainResult:
    """Features (+ augmentation) -> train -> calibrate -> export -> check ONNX -> held-out report.

    ``bpf_checks`` (class -> BpfCheck, from the drone profiles) go into the metadata; the
    share of calibration clips of those classes that pass their own check is printed."""
    t0 = time.perf_counter()
    classes = tuple(sorted({c.label for c in train_clips}))
    rng = np.random.default_rng(seed)
    X, y, _ = windows_of(train_clips, spec, classes, rng=rng, copies=copies, aug=aug)
    Xc, yc, gc = windows_of(cal_clips, spec, classes)
    log(f"features: {len(X)} training windows ({copies} augmented copies per clip), {len(Xc)} calibration windows, "
        f"{time.perf_counter() - t0:.1f} s")
    t1 = time.perf_counter()
    net = train_net(X, y, len(classes), seed=seed, epochs=epochs, hidden=hidden, log=log)
    log(f"training: {time.perf_counter() - t1:.1f} s")
    cal = calibrate(net, X, y, Xc, yc, gc, len(classes), quantile=quantile, min_confidence=min_confidence,
                    background_index=classes.index(BACKGROUND) if BACKGROUND in classes else None)
    log(f"calibration: temperature {cal['temperature']:.3f}, distance threshold {cal['distance_threshold']:.3f}")
    training = {
        "seed": seed, "epochs": epochs, "hidden": hidden, "augmented_copies": copies,
        "augmentation": {k: v for k, v in aug.__dict__.items()},
        "n_train_clips": len(train_clips), "n_calibration_clips": len(cal_clips), "n_test_clips": len(test_clips),
        "sources": sources or {},
        "command": " ".join(sys.argv) if sys.argv and sys.argv[0].endswith("train_identifier.py") else None,
    }
    meta_path = write_model(net, spec, classes, cal, training, out, bpf_checks=bpf_checks)
    if bpf_checks:
        own = [c for c in cal_clips if c.label in bpf_checks]
        ok = [bpf_checks[c.label].passes(bpf_checks[c.label].measure(c.audio, c.sample_rate_hz)) for c in own]
        log(f"physics check (clip BPF in the profile's flight band): {100 * np.mean(ok):.1f} % of {len(own)} "
            f"calibration clips pass their own profile's")
        training["bpf_check_calibration_pass"] = float(np.mean(ok)) if ok else None
    diff = max_onnx_torch_difference(net, out, Xc[:256] if len(Xc) else X[:256])
    log(f"ONNX vs torch: max |difference| {diff:.2e} over logits and embeddings")
    if not diff <= 1e-4:
        raise RuntimeError(f"{out}: ONNX output differs from torch by {diff:.3g} (> 1e-4)")
    ident = Identifier.load(out)
    results = identify_clips(ident, test_clips)
    known = [r for r in results if r.label in classes]
    acc = clip_report(known, classes, title="held-out clips", log=log) if known else float("nan")
    drone = [r for r in known if r.label != BACKGROUND]
    acc_drone = float(np.mean([r.name == r.label for r in drone])) if drone else float("nan")
    log(f"held-out drone clips correct: {100 * acc_drone:.1f} % of {len(drone)}")
    training["held_out_drone_clip_accuracy"] = acc_drone
    training["held_out_clip_accuracy"] = acc
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    meta["training"] = training
    meta_path.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return TrainResult(net, Identifier.load(out), classes, results, acc, diff, meta_path)


def with_background(train: list, cal: list, test: list, rng: np.random.Generator, *, n_train: int,
                    duration_s: float, spec: FeatureSpec) -> tuple[list, list, list]:
    """Add "no drone" clips (aim_mav.identify.dataset.background_clips) to the three splits."""
    if n_train <= 0:
        return list(train), list(cal), list(test)
    k = max(2, n_train // 4)
    b = background_clips(rng, n_train + 2 * k, duration_s=duration_s, sample_rate_hz=spec.sample_rate_hz)
    return list(train) + b[:n_train], list(cal) + b[n_train : n_train + k], list(test) + b[n_train + k :]


def _split_clips(clips: Sequence[Clip], rng: np.random.Generator, *, test_fraction: float, cal_fraction: float):
    groups = [c.group for c in clips]
    labels = [c.label for c in clips]
    test = split_groups(groups, labels, fraction=test_fraction, rng=rng)
    rest = [c for c in clips if c.group not in test]
    cal = split_groups([c.group for c in rest], [c.label for c in rest], fraction=cal_fraction, rng=rng)
    return ([c for c in rest if c.group not in cal], [c for c in rest if c.group in cal],
            [c for c in clips if c.group in test])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clips", type=Path, help="folder of labelled clips: one sub-folder per profile name")
    ap.add_argument("--sim", action="store_true", help="add simulator renders of the profiles")
    ap.add_argument("--profiles", default="", help="comma-separated profile names for --sim (default: all)")
    ap.add_argument("--exclude", default="", help="comma-separated profiles left out of training (rendered as unknown tests)")
    ap.add_argument("--sim-train", type=int, default=32, help="training renders per profile")
    ap.add_argument("--sim-cal", type=int, default=6, help="calibration renders per profile")
    ap.add_argument("--sim-test", type=int, default=10, help="held-out test renders per profile")
    ap.add_argument("--sim-clip-s", type=float, default=3.0, help="length of one render in seconds")
    ap.add_argument("--out", type=Path, required=True, help="output .onnx (the .json goes beside it)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--hidden", type=int, default=48)
    ap.add_argument("--copies", type=int, default=2, help="augmented copies per training clip")
    ap.add_argument("--background", type=int, default=-1,
                    help="training clips of 'no drone' sound (a _background class answered as unknown); "
                         "default: as many as a drone class has")
    ap.add_argument("--others", type=int, default=-1,
                    help="renders of made-up drones unlike the profiles, as _background (outlier exposure); "
                         "default: twice a profile's training renders (with --sim)")
    ap.add_argument("--quantile", type=float, default=0.99, help="calibration quantile of the unknown-distance threshold")
    args = ap.parse_args(argv)
    if args.clips is None and not args.sim:
        ap.error("give --clips DIR and/or --sim")
    from aim_mav.config import load_drone, params_dir

    spec = FeatureSpec()
    rng = np.random.default_rng(args.seed)
    train, cal, test, unknown_test = [], [], [], []
    sources: dict = {}
    bpf_checks: dict = {}
    if args.clips is not None:
        clips = load_clip_folder(args.clips, spec)
        a, b, c = _split_clips(clips, rng, test_fraction=0.25, cal_fraction=0.2)
        train += a; cal += b; test += c
        sources["clips"] = str(args.clips)
    if args.sim:
        names = [n for n in args.profiles.split(",") if n] or sorted(f.stem for f in (params_dir() / "drones").glob("*.yaml"))
        excl = [n for n in args.exclude.split(",") if n]
        profiles = [load_drone(n) for n in names if n not in excl]
        bpf_checks = {p.name: BpfCheck.from_profile(p) for p in profiles}
        t0 = time.perf_counter()
        base = 1000 * args.seed
        tr = range(base, base + args.sim_train)
        ca = range(base + 500, base + 500 + args.sim_cal)
        te = range(base + 800, base + 800 + args.sim_test)
        train += sim_clips(profiles, tr, duration_s=args.sim_clip_s, spec=spec, tag="train")
        cal += sim_clips(profiles, ca, duration_s=args.sim_clip_s, spec=spec, tag="cal")
        test += sim_clips(profiles, te, duration_s=args.sim_clip_s, spec=spec, tag="test")
        n_others = args.others if args.others >= 0 else 2 * args.sim_train
        if n_others:
            fakes = other_drones(profiles, np.random.default_rng([args.seed, 77]), n_others + 2 * max(1, n_others // 4))
            k = max(1, n_others // 4)
            train += sim_clips(fakes[:n_others], [base + 300], duration_s=args.sim_clip_s, spec=spec, tag="train", label=BACKGROUND)
            cal += sim_clips(fakes[n_others:n_others + k], [base + 600], duration_s=args.sim_clip_s, spec=spec, tag="cal", label=BACKGROUND)
            test += sim_clips(fakes[n_others + k:], [base + 900], duration_s=args.sim_clip_s, spec=spec, tag="test", label=BACKGROUND)
        if excl:
            unknown_test += sim_clips([load_drone(n) for n in excl], te, duration_s=args.sim_clip_s, spec=spec, tag="test")
        print(f"simulator: {len(train) + len(cal) + len(test) + len(unknown_test)} renders of {args.sim_clip_s:g} s "
              f"in {time.perf_counter() - t0:.1f} s")
        sources["sim"] = {"profiles": [p.name for p in profiles], "excluded": excl, "train_seeds": [tr.start, tr.stop],
                          "calibration_seeds": [ca.start, ca.stop], "test_seeds": [te.start, te.stop],
                          "clip_s": args.sim_clip_s, "other_drones": n_others}
    n_bg = args.background if args.background >= 0 else max(
        sum(c.label == lb for c in train) for lb in {c.label for c in train} - {BACKGROUND})
    train, cal, test = with_background(train, cal, test, rng, n_train=n_bg,
                                       duration_s=args.sim_clip_s if args.sim else 2.0, spec=spec)
    sources["background_clips"] = n_bg
    res = train_and_export(train, cal, test, out=args.out, spec=spec, seed=args.seed, epochs=args.epochs,
                           hidden=args.hidden, copies=args.copies, quantile=args.quantile, sources=sources,
                           bpf_checks=bpf_checks)
    if unknown_test:
        u = identify_clips(res.identifier, unknown_test)
        share = float(np.mean([r.name == "unknown" for r in u]))
        print(f"profiles left out of training ({', '.join(excl)}): {100 * share:.1f} % answered 'unknown' "
              f"({len(u)} clips; best matches: {sorted({r.best_match for r in u if r.name != 'unknown'})})")
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} kB) and {res.meta_path.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
