"""A preallocated single-producer / single-consumer ring of captured frames, channels first.

The PortAudio callback is the producer: :meth:`CaptureRing.write` copies one block
``indata`` [shape=(n_frames, n_channels)] (sounddevice's layout) into the ring as
``buf[:, i:i+n] = indata.T``. That is the one transpose to channels first
(CONVENTIONS.md, "Arrays have one layout"); it allocates nothing. The consumer reads any
frame range that is still in the ring with :meth:`CaptureRing.read` and learns whether the
producer overwrote it meanwhile (an *overrun*: the consumer fell more than the ring's
capacity behind).

Frame indices are absolute (frames since the stream started), so ``written`` only grows.
Under CPython's GIL an ``int`` attribute store is atomic, and the producer publishes
``written`` only after the copy, so the consumer never sees a frame index whose samples
are not yet there. Each block's arrival time (``time.monotonic()`` taken first thing in
the callback) is kept in a second preallocated ring, so the consumer can tell when the
last sample of a window arrived (the start of the latency budget).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CaptureRing"]


class CaptureRing:
    """Ring buffer ``buf`` [shape=(n_channels, capacity_frames)] plus block arrival times.

    ``n_block_records`` bounds how many recent blocks keep their arrival time; it must
    cover the ring (capacity / smallest block), which the default does for blocks of
    16 frames or more in a 2 s ring at 48 kHz.
    """

    def __init__(
        self,
        n_channels: int,
        capacity_frames: int,
        *,
        dtype: np.dtype | str = np.int16,
        n_block_records: int = 8192,
    ) -> None:
        if n_channels < 1:
            raise ValueError(f"{n_channels=} must be at least 1")
        if capacity_frames < 2:
            raise ValueError(f"{capacity_frames=} must be at least 2")
        self.n_channels = int(n_channels)
        self.capacity = int(capacity_frames)
        self.buf = np.zeros((self.n_channels, self.capacity), dtype=dtype)
        self._n_rec = int(n_block_records)
        self._blk_end = np.zeros(self._n_rec, dtype=np.int64)
        self._blk_time = np.zeros(self._n_rec, dtype=np.float64)
        self.written = 0          # frames written since the start (published after the copy)
        self.n_blocks = 0         # blocks written
        self.max_block = 0        # largest block seen (the overwrite margin)
        self.last_arrival_s = float("nan")

    # -- producer (audio callback) -------------------------------------------------------
    def write(self, indata: np.ndarray, arrival_s: float) -> None:
        """Copy one block [shape=(n_frames, n_channels)] in; no allocation, no locks."""
        n = indata.shape[0]
        if n == 0:
            return
        if n > self.max_block:
            self.max_block = n
        w = self.written
        cap = self.capacity
        if n >= cap:  # absurd block: keep its newest part only
            indata = indata[n - cap :]
            w += n - cap
            n = cap
        i = w % cap
        first = min(n, cap - i)
        self.buf[:, i : i + first] = indata[:first].T
        if first < n:
            self.buf[:, : n - first] = indata[first:].T
        k = self.n_blocks % self._n_rec
        self._blk_end[k] = w + n
        self._blk_time[k] = arrival_s
        self.n_blocks += 1
        self.last_arrival_s = arrival_s
        self.written = w + n

    # -- consumer --------------------------------------------------------------------------
    def oldest_safe(self) -> int:
        """Oldest absolute frame the producer cannot be overwriting right now."""
        return self.written + self.max_block - self.capacity

    def read(self, start: int, n: int, channels: np.ndarray | list[int] | tuple[int, ...]) -> np.ndarray | None:
        """Frames ``[start, start + n)`` of ``channels`` [shape=(len(channels), n)], a copy.

        Returns ``None`` when part of the range was (or may have been) overwritten
        before or during the copy: the consumer fell behind by more than the ring holds.
        """
        if n > self.capacity - self.max_block:
            raise ValueError(f"{n=} frames cannot be read from a ring of {self.capacity} (block {self.max_block})")
        if start < self.oldest_safe():
            return None
        cap = self.capacity
        i = start % cap
        first = min(n, cap - i)
        if first == n:
            out = self.buf[channels, i : i + n]
        else:
            out = np.concatenate([self.buf[channels, i:], self.buf[channels, : n - first]], axis=1)
        if start < self.oldest_safe():  # overwritten while we copied
            return None
        return out

    def arrival_of(self, frame_end: int, hint: int = 0) -> tuple[float, int]:
        """Arrival time of the block holding frame ``frame_end - 1``; also a search hint.

        ``hint`` is the block index returned by the previous call (windows are read in
        order, so the search is short). NaN if the block's record was already recycled.
        """
        lo = max(hint, self.n_blocks - self._n_rec)
        k = lo
        while k < self.n_blocks and self._blk_end[k % self._n_rec] < frame_end:
            k += 1
        if k >= self.n_blocks:
            return float("nan"), lo
        return float(self._blk_time[k % self._n_rec]), k
