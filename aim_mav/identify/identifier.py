"""Drone identification at run time: MFCC sequences -> LSTM (ONNX, onnxruntime) -> profile.

The model (trained by ``tools/train_identifier.py``, after DronePrint, Kolamunna et al.
2021, as the paper's Sec. 4.2 does) maps one window of MFCC frames to class logits and an
embedding (the time-mean of the LSTM outputs). A clip's answer combines its windows:

* confidence: temperature-calibrated softmax p_w = softmax(logits_w / T) averaged over
  the windows; the best class is its argmax (T fitted on held-out windows, Guo et al. 2017).
* "unknown" when the sound matches no profile well: the Mahalanobis distance of each
  window's embedding e_w to the best class mean, d_w^2 = (e_w - mu_c)' P (e_w - mu_c) with
  a precision P shared by the classes (Lee et al. 2018), has a median over the windows
  above the threshold calibrated on held-out windows of known drones, or the confidence is
  below ``min_confidence``. A softmax alone is confidently wrong on drones it never heard;
  the distance is what rejects them. A model may also have a ``_background`` class
  (noise, tones, no drone): when it wins, the answer is "unknown" too.
* physics: when the metadata holds the drone profile of the best class (``bpf_check``,
  written by the training tool for simulator-trained profiles), the clip's BPF measured
  for that profile must be one the drone can fly at over the clip's length
  (:mod:`aim_mav.identify.bpfcheck`); else "unknown". A drone whose rotor tone is outside
  every profile's flight band is unknown by definition, whatever the network says.

The model file is an ``.onnx`` with a ``.json`` of metadata beside it (classes, feature
parameters, calibration, the sha256 of the ``.onnx``); a missing or corrupt pair is a
:class:`ModelError` naming the file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from aim_mav.errors import AimWarning, AudioFormatError, ConfigError
from aim_mav.identify.bpfcheck import BpfCheck
from aim_mav.identify.dataset import BACKGROUND
from aim_mav.identify.features import FeatureSpec, check_mono, clip_features, resample_to

__all__ = [
    "Identification",
    "Identifier",
    "ModelError",
    "UNKNOWN",
    "METADATA_FORMAT",
    "shipped_model_path",
    "metadata_path_for",
]

UNKNOWN = "unknown"
METADATA_FORMAT = "aim-mav-identifier"
METADATA_VERSION = 1


class ModelError(ConfigError):
    """An identifier model (.onnx) or its metadata (.json) is missing, corrupt or inconsistent."""


def shipped_model_path() -> Path:
    """The model shipped in the package: aim_mav/models/identifier.onnx."""
    return Path(str(resources.files("aim_mav.models"))) / "identifier.onnx"


def metadata_path_for(model_path: str | os.PathLike[str]) -> Path:
    """The metadata file of a model: same name, ``.json``."""
    return Path(model_path).with_suffix(".json")


@dataclass(frozen=True)
class Identification:
    """The identifier's answer for one clip (or one window).

    ``name`` is a profile name (params/drones) or ``"unknown"``; ``best_match`` the closest
    class even when ``name`` is unknown; ``confidence`` the calibrated probability of
    ``best_match`` (0..1); ``distance`` the median Mahalanobis distance of the windows'
    embeddings to that class and ``distance_threshold`` the limit above which the sound is
    called unknown; ``bpf_accepted_hz`` the BPF band ``best_match`` can fly at over the clip
    and ``bpf_hz`` the clip's strongest rotor comb inside it (nan: none strong enough to be
    that drone's; both None when the model has no profile for it, or the network already
    said unknown); ``resampled_from_hz`` the input rate when the audio was resampled to the
    model's rate (None otherwise).
    """

    name: str
    confidence: float
    best_match: str
    distance: float
    distance_threshold: float
    n_windows: int
    probabilities: Mapping[str, float] = field(default_factory=dict)
    resampled_from_hz: float | None = None
    bpf_hz: float | None = None
    bpf_accepted_hz: tuple[float, float] | None = None

    @property
    def is_known(self) -> bool:
        return self.name != UNKNOWN

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "confidence": round(self.confidence, 6),
            "best_match": self.best_match,
            "distance": round(self.distance, 6),
            "distance_threshold": round(self.distance_threshold, 6),
            "n_windows": self.n_windows,
            "probabilities": {k: round(v, 6) for k, v in self.probabilities.items()},
            "resampled_from_hz": self.resampled_from_hz,
            "bpf_hz": None if self.bpf_hz is None or not math.isfinite(self.bpf_hz) else round(self.bpf_hz, 3),
            "bpf_accepted_hz": None if self.bpf_accepted_hz is None else [round(v, 3) for v in self.bpf_accepted_hz],
        }


def _softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)


@dataclass(frozen=True, eq=False)
class _Calibration:
    temperature: float
    class_means: np.ndarray      # [shape=(n_classes, n_embed)]
    precision: np.ndarray        # [shape=(n_embed, n_embed)]
    distance_threshold: float
    min_confidence: float
    bpf_checks: Mapping[str, BpfCheck] = field(default_factory=dict)


class Identifier:
    """A loaded identifier model. Make one with :meth:`load`; it is read-only afterwards."""

    def __init__(self, session: Any, metadata: Mapping[str, Any], *, path: Path, spec: FeatureSpec,
                 classes: tuple[str, ...], calibration: _Calibration) -> None:
        self._session = session
        self._input = session.get_inputs()[0].name
        self.metadata = metadata
        self.path = path
        self.spec = spec
        self.classes = classes
        self._cal = calibration
        self._plan = spec.mfcc_plan()

    # -- loading -----------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None, *, threads: int = 1) -> Identifier:
        """Load ``path`` (an .onnx with its .json beside it), or the shipped model when None.

        Inference runs on ``threads`` CPU threads (1 by default: the tracker owns the rest).
        """
        model_path = shipped_model_path() if path is None else Path(path)
        if model_path.suffix == ".json":
            model_path = model_path.with_suffix(".onnx")
        meta_path = metadata_path_for(model_path)
        if not model_path.is_file():
            hint = " (no model is shipped yet: train one with tools/train_identifier.py)" if path is None else ""
            raise ModelError(f"{model_path}: no such model file{hint}")
        if not meta_path.is_file():
            raise ModelError(f"{meta_path}: no such file (the metadata that must sit beside {model_path.name})")
        meta = _read_metadata(meta_path)
        spec, classes, cal = _parse_metadata(meta, meta_path)
        blob = model_path.read_bytes()
        want = meta.get("onnx_sha256")
        if want is not None and hashlib.sha256(blob).hexdigest() != want:
            raise ModelError(f"{model_path}: contents do not match the sha256 in {meta_path.name} (corrupt or replaced)")
        import onnxruntime as ort  # only here: a heavy import

        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads)
        so.inter_op_num_threads = 1
        so.log_severity_level = 3
        try:
            session = ort.InferenceSession(blob, so, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own exception types
            raise ModelError(f"{model_path}: not a loadable ONNX model ({str(err).splitlines()[0][:200]})") from err
        outs = [o.name for o in session.get_outputs()]
        if len(session.get_inputs()) != 1 or outs[:2] != ["logits", "embedding"]:
            raise ModelError(f"{model_path}: expected one input and outputs [logits, embedding], got {outs}")
        shape = session.get_inputs()[0].shape
        if len(shape) != 3 or shape[2] != spec.n_features:
            raise ModelError(f"{model_path}: input shape {shape} does not take {spec.n_features} features per frame ({meta_path.name})")
        ident = cls(session, meta, path=model_path, spec=spec, classes=classes, calibration=cal)
        probe = ident.run_features(np.zeros((1, spec.n_frames, spec.n_features), np.float32))
        if probe[0].shape != (1, len(classes)) or probe[1].shape[1] != cal.class_means.shape[1]:
            raise ModelError(f"{model_path}: outputs {probe[0].shape}, {probe[1].shape} disagree with {len(classes)} classes in {meta_path.name}")
        return ident

    # -- inference ---------------------------------------------------------------------
    @property
    def bpf_checks(self) -> Mapping[str, BpfCheck]:
        """The physics check of each class that has a drone profile in the metadata."""
        return self._cal.bpf_checks

    @property
    def min_duration_s(self) -> float:
        """The shortest clip the model can identify: one window."""
        return self.spec.window_s

    def run_features(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw model outputs for features [shape=(n, n_frames, n_features)]: logits and embeddings."""
        logits, emb = self._session.run(None, {self._input: np.ascontiguousarray(features, dtype=np.float32)})[:2]
        return np.asarray(logits, np.float64), np.asarray(emb, np.float64)

    def features(self, audio_mono: np.ndarray, sample_rate_hz: float) -> tuple[np.ndarray, float | None]:
        """Model inputs of a clip, resampled to the model's rate when needed (with an AimWarning).

        Returns the features [shape=(n_windows, n_frames, n_features)] and the original rate
        when resampling happened (None otherwise).
        """
        feats, _, resampled = self._prepare(audio_mono, sample_rate_hz)
        return feats, resampled

    def _prepare(self, audio_mono: np.ndarray, sample_rate_hz: float) -> tuple[np.ndarray, np.ndarray, float | None]:
        """(features, the mono clip at the model's rate, the original rate when resampled)."""
        x = check_mono(audio_mono)
        fs = float(sample_rate_hz)
        if not (math.isfinite(fs) and fs > 0):
            raise AudioFormatError(f"sample rate {sample_rate_hz!r} Hz: expected a positive number")
        need_hz = 2.0 * self.spec.fmax_hz
        if fs < need_hz:
            raise AudioFormatError(
                f"sample rate {fs:g} Hz is too low: the identifier's features reach {self.spec.fmax_hz:g} Hz "
                f"and need at least {need_hz:g} Hz (the model runs at {self.spec.sample_rate_hz} Hz)"
            )
        resampled = None
        if not math.isclose(fs, self.spec.sample_rate_hz):
            warnings.warn(
                f"identify: audio at {fs:g} Hz resampled to the model's {self.spec.sample_rate_hz} Hz "
                "(scipy.signal.resample_poly)", AimWarning, stacklevel=3,
            )
            x = resample_to(x, fs, self.spec.sample_rate_hz)
            resampled = fs
        if x.size < self.spec.window_samples:
            raise AudioFormatError(
                f"clip of {x.size / self.spec.sample_rate_hz:.3f} s is shorter than the "
                f"{self.spec.window_s:g} s the identifier needs ({self.path.name})"
            )
        return clip_features(x, self.spec, plan=self._plan), x, resampled

    def decide(self, logits: np.ndarray, embeddings: np.ndarray, *, resampled_from_hz: float | None = None) -> Identification:
        """Combine the windows of one clip into an :class:`Identification` (rules in the module docstring)."""
        cal = self._cal
        p = _softmax(logits / cal.temperature).mean(axis=0)
        best = int(np.argmax(p))
        diff = embeddings - cal.class_means[best]
        d = np.sqrt(np.maximum(np.einsum("ni,ij,nj->n", diff, cal.precision, diff), 0.0))
        dist = float(np.median(d))
        conf = float(p[best])
        known = dist <= cal.distance_threshold and conf >= cal.min_confidence and self.classes[best] != BACKGROUND
        return Identification(
            name=self.classes[best] if known else UNKNOWN,
            confidence=conf,
            best_match=self.classes[best],
            distance=dist,
            distance_threshold=cal.distance_threshold,
            n_windows=int(logits.shape[0]),
            probabilities={c: float(v) for c, v in zip(self.classes, p)},
            resampled_from_hz=resampled_from_hz,
        )

    def check_bpf(self, answer: Identification, audio_model_rate: np.ndarray, *,
                  cache: dict[str, tuple[float, tuple[float, float], bool]] | None = None) -> Identification:
        """Apply the physics check (module docstring) to a known ``answer`` for the clip
        ``audio_model_rate`` (mono, at the model's rate); unknown answers and classes without
        a profile in the metadata pass through unchanged. ``cache`` keeps one measurement per
        class for the windows of one clip."""
        check = self._cal.bpf_checks.get(answer.name) if answer.is_known else None
        if check is None:
            return answer
        if cache is not None and answer.name in cache:
            bpf_hz, band, ok = cache[answer.name]
        else:
            measured = check.measure(audio_model_rate, self.spec.sample_rate_hz)
            bpf_hz, ok = measured.bpf_hz, check.passes(measured)
            band = check.accepted_hz(audio_model_rate.size / self.spec.sample_rate_hz)
            if cache is not None:
                cache[answer.name] = (bpf_hz, band, ok)
        return replace(answer, name=answer.name if ok else UNKNOWN, bpf_hz=bpf_hz, bpf_accepted_hz=band)

    def identify(self, audio_mono: np.ndarray, sample_rate_hz: float) -> Identification:
        """Identify the drone in a mono clip [shape=(n_samples,)] of at least ``min_duration_s``."""
        feats, x, resampled = self._prepare(audio_mono, sample_rate_hz)
        logits, emb = self.run_features(feats)
        return self.check_bpf(self.decide(logits, emb, resampled_from_hz=resampled), x)

    def identify_windows(self, audio_mono: np.ndarray, sample_rate_hz: float) -> list[Identification]:
        """One answer per window of the clip (feed them to :class:`IdentityVote` for a stream).

        The physics check runs once per named class on the whole clip (its flight band
        narrows with the clip's length) and applies to every window naming that class.
        """
        feats, x, resampled = self._prepare(audio_mono, sample_rate_hz)
        logits, emb = self.run_features(feats)
        cache: dict[str, tuple[float, tuple[float, float], bool]] = {}
        return [self.check_bpf(self.decide(logits[i : i + 1], emb[i : i + 1], resampled_from_hz=resampled), x, cache=cache)
                for i in range(len(logits))]


def _read_metadata(meta_path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ModelError(f"{meta_path}: cannot read ({err})") from err
    except json.JSONDecodeError as err:
        raise ModelError(f"{meta_path}: not valid JSON (line {err.lineno}: {err.msg})") from err
    if not isinstance(meta, dict) or meta.get("format") != METADATA_FORMAT:
        raise ModelError(f"{meta_path}: not identifier metadata (expected \"format\": \"{METADATA_FORMAT}\")")
    if meta.get("format_version") != METADATA_VERSION:
        raise ModelError(f"{meta_path}: format_version {meta.get('format_version')!r}; this aim-mav reads {METADATA_VERSION}")
    return meta


def _parse_metadata(meta: Mapping[str, Any], meta_path: Path) -> tuple[FeatureSpec, tuple[str, ...], _Calibration]:
    try:
        spec = FeatureSpec.from_dict(meta["features"], source=str(meta_path))
        classes = tuple(str(c) for c in meta["classes"])
        c = meta["calibration"]
        means = np.asarray(c["class_means"], dtype=np.float64)
        prec = np.asarray(c["precision"], dtype=np.float64)
        cal = _Calibration(
            temperature=float(c["temperature"]),
            class_means=means,
            precision=prec,
            distance_threshold=float(c["distance_threshold"]),
            min_confidence=float(c["min_confidence"]),
            bpf_checks={str(k): BpfCheck.from_dict(v) for k, v in meta.get("bpf_check", {}).items()},
        )
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{meta_path}: incomplete or malformed metadata ({type(err).__name__}: {err})") from err
    if len([c for c in classes if c != BACKGROUND]) < 2 or len(set(classes)) != len(classes) or UNKNOWN in classes:
        raise ModelError(f"{meta_path}: classes {list(classes)}: expected >= 2 distinct names, none '{UNKNOWN}'")
    if means.ndim != 2 or means.shape[0] != len(classes) or prec.shape != (means.shape[1], means.shape[1]):
        raise ModelError(f"{meta_path}: calibration shapes {means.shape}, {prec.shape} disagree with {len(classes)} classes")
    if set(cal.bpf_checks) - set(classes):
        raise ModelError(f"{meta_path}: bpf_check names {sorted(set(cal.bpf_checks) - set(classes))}, not classes of the model")
    if not (cal.temperature > 0 and cal.distance_threshold > 0 and 0 <= cal.min_confidence <= 1):
        raise ModelError(f"{meta_path}: calibration values out of range (temperature, threshold > 0; 0 <= min_confidence <= 1)")
    return spec, classes, cal
