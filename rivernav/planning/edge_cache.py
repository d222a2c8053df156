"""What BIT* already knows of an edge, kept across batches: its collision result and its turn-free cost
in each direction, in one record per undirected edge.

An open-addressing hash table (linear probing, at most half full) in two flat arrays, so the compiled
edge pass (`batch_edges`) finds all it knows of an edge, both directions included, in one lookup without
the GIL: one or two probes, where sorted arrays with binary search take ~20 dependent reads (the lookups
are most of the edge pass; history in benchmarks/results/bitstar_history.md).

numba caches each compiled function by its own source file only: after editing `find` or `_home` here,
delete rivernav/planning/__pycache__/*.nbi and *.nbc, or `batch_edges.edge_pass` keeps the old copy.
"""

from __future__ import annotations

import numpy as np
from numba import njit

ID_BITS = 31  # a key packs the edge's two stable state ids, lower first: (low << ID_BITS) | high
EMPTY = -1  # key of an unused slot (real keys are >= 0)
MIN_CAPACITY = 16  # a new table is small (a search's first batch stores nothing until the second); it grows x4
# Columns of a record: collision free (1.0) or not (0.0); cost low id -> high id; cost high -> low (NaN: unpriced).
FREE, LOW_TO_HIGH, HIGH_TO_LOW = 0, 1, 2


class EdgeCache:
    """Collision results and turn-free costs of edges, keyed by their end states' stable ids.

    `keys` and `values` (one row of FREE, LOW_TO_HIGH, HIGH_TO_LOW per slot) are the table itself, for `find`.
    """

    def __init__(self):
        self.keys = np.full(MIN_CAPACITY, EMPTY, dtype=np.int64)
        self.values = np.full((MIN_CAPACITY, 3), np.nan)
        self.count = 0
        self.pending: list[tuple] = []

    def __len__(self) -> int:
        return self.count

    @staticmethod
    def key(ids_a, ids_b) -> np.ndarray:
        ids_a, ids_b = np.asarray(ids_a, np.int64), np.asarray(ids_b, np.int64)
        return np.minimum(ids_a, ids_b) << ID_BITS | np.maximum(ids_a, ids_b)

    @staticmethod
    def column(ids_from, ids_to) -> np.ndarray:
        """The record column holding the cost of each edge in the direction from -> to."""
        return np.where(np.asarray(ids_from) < np.asarray(ids_to), LOW_TO_HIGH, HIGH_TO_LOW)

    def stage(self, checked: np.ndarray, free: np.ndarray, priced: np.ndarray, columns: np.ndarray,
              costs: np.ndarray) -> None:
        """Hold a batch's new collision results and costs until `flush` (MEO-BIT* flushes on one thread
        while another builds the next batch's neighbour grid)."""
        self.pending.append((checked, free, priced, columns, costs))

    def flush(self) -> None:
        """Store what `stage` held; the table is complete again."""
        for checked, free, priced, columns, costs in self.pending:
            self.add_checked(checked, free)
            self.set_costs(priced, columns, costs)
        self.pending = []

    def add_checked(self, keys: np.ndarray, free: np.ndarray) -> None:
        """Store the collision results of new edges (not in the cache yet, each once), still unpriced."""
        keys = np.asarray(keys, np.int64)
        if (self.count + len(keys)) * 2 > len(self.keys):
            self._grow(self.count + len(keys))
        records = np.full((len(keys), 3), np.nan)
        records[:, FREE] = np.asarray(free, bool)
        _insert(self.keys, self.values, keys, records)
        self.count += len(keys)

    def set_costs(self, keys: np.ndarray, columns: np.ndarray, costs: np.ndarray) -> None:
        """Record the costs of edges already stored (their collision results are known)."""
        _set(self.keys, self.values, np.asarray(keys, np.int64), np.asarray(columns, np.int64),
             np.asarray(costs, float))

    def _grow(self, entries: int) -> None:
        capacity = len(self.keys)
        while entries * 2 > capacity:
            capacity *= 4  # a plan's cache grows to ~10^6 edges: x4 rehashes a third as often as x2
        used = self.keys != EMPTY
        old_keys, old_values = self.keys[used], self.values[used]
        self.keys = np.full(capacity, EMPTY, dtype=np.int64)
        self.values = np.full((capacity, 3), np.nan)
        _insert(self.keys, self.values, old_keys, old_values)


def warm_up() -> None:
    """Compile (first run on a machine) or load from numba's disk cache the table's loops, with exactly the
    argument types `EdgeCache` passes (another type would compile another version inside a planning budget)."""
    table = EdgeCache()
    table.add_checked(np.array([7], dtype=np.int64), np.array([True]))
    table.set_costs(np.array([7], dtype=np.int64), np.array([1]), np.array([1.0]))


@njit(nogil=True, cache=True, inline="always")
def _home(key, mask):
    """The slot a key's probe starts at: a 64-bit mix (MurmurHash3's finaliser) of the key, masked."""
    h = np.uint64(key)
    h = (h ^ (h >> np.uint64(33))) * np.uint64(0xFF51AFD7ED558CCD)
    h = (h ^ (h >> np.uint64(33))) * np.uint64(0xC4CEB9FE1A85EC53)
    return np.int64((h ^ (h >> np.uint64(33))) & np.uint64(mask))


@njit(nogil=True, cache=True)
def find(keys, key):
    """Slot of key in the table, or -1."""
    mask = len(keys) - 1
    at = _home(key, mask)
    while keys[at] != EMPTY:
        if keys[at] == key:
            return at
        at = (at + 1) & mask
    return -1


@njit(nogil=True, cache=True)
def _insert(keys, values, new_keys, new_values):
    mask = len(keys) - 1
    for i in range(len(new_keys)):
        at = _home(new_keys[i], mask)
        while keys[at] != EMPTY:
            at = (at + 1) & mask
        keys[at] = new_keys[i]
        values[at] = new_values[i]


@njit(nogil=True, cache=True)
def _set(keys, values, which, columns, costs):
    for i in range(len(which)):
        at = find(keys, which[i])
        if at < 0:
            raise KeyError("set_costs: an edge whose collision result was never stored")
        values[at, columns[i]] = costs[i]
