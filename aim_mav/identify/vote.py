"""A stable identity for a stream: majority vote over a sliding window of answers."""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass

from aim_mav.identify.identifier import UNKNOWN, Identification

__all__ = ["IdentityVote", "VoteResult"]


@dataclass(frozen=True)
class VoteResult:
    """The stable answer: ``name`` (a profile or "unknown"), the ``share`` of the last
    ``n_votes`` answers that agree with it, and the mean confidence of those answers."""

    name: str
    share: float
    n_votes: int
    confidence: float


class IdentityVote:
    """Majority over the last ``window`` answers, with hysteresis.

    The answer changes to a name only when that name holds more than ``min_share`` of the
    window (a strict majority by default); without such a majority the current answer is
    kept while it still has votes in the window, so stray windows cannot flip it. Until ``min_votes``
    answers are in, the answer is "unknown". "unknown" answers vote too: a stream of
    unrecognised sound settles on "unknown".
    """

    def __init__(self, *, window: int = 9, min_share: float = 0.5, min_votes: int = 3) -> None:
        if window < 1:
            raise ValueError(f"{window=} must be >= 1")
        if not 0.0 <= min_share < 1.0:
            raise ValueError(f"{min_share=} must be in [0, 1)")
        if not 1 <= min_votes <= window:
            raise ValueError(f"{min_votes=} must be between 1 and {window=}")
        self.window = window
        self.min_share = min_share
        self.min_votes = min_votes
        self._answers: deque[Identification] = deque(maxlen=window)
        self._current = UNKNOWN

    def update(self, answer: Identification) -> VoteResult:
        """Add one answer (a window or a chunk of the stream) and return the stable answer."""
        self._answers.append(answer)
        return self.result()

    def reset(self) -> None:
        self._answers.clear()
        self._current = UNKNOWN

    def result(self) -> VoteResult:
        n = len(self._answers)
        if n < self.min_votes:
            return VoteResult(UNKNOWN, 0.0, n, 0.0)
        counts = Counter(a.name for a in self._answers)
        top, top_n = max(counts.items(), key=lambda kv: (kv[1], kv[0] == self._current))
        if top_n / n > self.min_share:
            self._current = top
        elif counts.get(self._current, 0) == 0:
            self._current = UNKNOWN        # no majority, and the old answer has no votes left
        cur_n = counts.get(self._current, 0)
        conf = [a.confidence for a in self._answers if a.name == self._current]
        return VoteResult(self._current, cur_n / n, n, float(sum(conf) / len(conf)) if conf else 0.0)
