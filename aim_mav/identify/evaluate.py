"""Held-out evaluation of an identifier: answers per clip and confusion matrices (no torch)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aim_mav.identify.dataset import BACKGROUND, Clip
from aim_mav.identify.identifier import Identifier

__all__ = ["ClipResult", "confusion", "format_confusion", "expected_answer", "identify_clips", "clip_report"]


def confusion(y_true: Sequence[int], y_pred: Sequence[int], n_rows: int, n_cols: int) -> np.ndarray:
    m = np.zeros((n_rows, n_cols), dtype=int)
    for t, p in zip(y_true, y_pred):
        m[t, p] += 1
    return m


def format_confusion(m: np.ndarray, rows: Sequence[str], cols: Sequence[str]) -> str:
    w = max(len(r) for r in rows) + 1
    cw = max(6, max(len(c) for c in cols) + 1)
    head = " " * w + "".join(f"{c:>{cw}}" for c in cols)
    lines = [head] + [f"{r:<{w}}" + "".join(f"{v:>{cw}d}" for v in row) for r, row in zip(rows, m)]
    return "\n".join(lines)


@dataclass(frozen=True)
class ClipResult:
    label: str
    group: str
    name: str
    best_match: str
    confidence: float
    distance: float


def identify_clips(ident: Identifier, clips: Sequence[Clip]) -> list[ClipResult]:
    out = []
    for c in clips:
        r = ident.identify(c.audio, c.sample_rate_hz)
        out.append(ClipResult(c.label, c.group, r.name, r.best_match, r.confidence, r.distance))
    return out


def expected_answer(label: str, classes: Sequence[str]) -> str:
    """What a clip of ``label`` should be called: its label if trained on, else "unknown"."""
    return label if label in classes and label != BACKGROUND else "unknown"


def clip_report(results: Sequence[ClipResult], classes: Sequence[str], *, title: str, log=print) -> float:
    """Print the clip-level confusion matrix (columns: the drone classes and 'unknown');
    returns the share of clips answered as expected (:func:`expected_answer`)."""
    rows = sorted({r.label for r in results})
    cols = [c for c in classes if c != BACKGROUND] + ["unknown"]
    m = confusion([rows.index(r.label) for r in results], [cols.index(r.name) for r in results], len(rows), len(cols))
    acc = float(np.mean([expected_answer(r.label, classes) == r.name for r in results])) if results else float("nan")
    log(f"{title}: {len(results)} clips, {100 * acc:.1f} % correct (rows: truth, columns: answer)")
    log(format_confusion(m, rows, cols))
    return acc
