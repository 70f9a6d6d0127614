"""The least-recently-used store of a run's propagators and integral matrices."""

from __future__ import annotations

from collections import OrderedDict

from numpy.typing import NDArray

__all__ = ["MatrixStore"]


class MatrixStore:
    """Arrays keyed by ``(region pattern, kind, level)``, least recently used evicted first
    once their total size exceeds ``budget`` bytes."""

    def __init__(self, budget: float):
        self.budget = budget
        self.nbytes = 0
        self.peak = 0
        self.rebuilt = 0
        self._data: OrderedDict = OrderedDict()
        self._seen: set = set()

    def pin(self, nbytes: int) -> None:
        """Count ``nbytes`` held elsewhere (and not evictable) against the budget."""
        self.nbytes += nbytes
        self._evict()

    def _evict(self) -> None:
        while self.nbytes > self.budget and self._data:
            _, old = self._data.popitem(last=False)
            self.nbytes -= old.nbytes
        self.peak = max(self.peak, self.nbytes)

    def clear(self) -> None:
        self._data.clear()
        self.nbytes = 0

    def __contains__(self, key) -> bool:
        return key in self._data

    def get(self, key):
        value = self._data.get(key)
        if value is not None:
            self._data.move_to_end(key)
        return value

    def put(self, key, value: NDArray) -> NDArray:
        old = self._data.pop(key, None)  # a key put again replaces its array: not a rebuild
        if old is not None:
            self.nbytes -= old.nbytes
        elif key in self._seen:
            self.rebuilt += 1
        self._seen.add(key)
        self.nbytes += value.nbytes
        self._evict()  # (held between insertions: an insertion may pass the budget by one array)
        self._data[key] = value
        return value
