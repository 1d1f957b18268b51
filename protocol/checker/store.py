"""Visited-state stores: the explored keys numbered in discovery order, and parent pointers.

Two stores share one interface (`StateStore`), so a `protocol.checker.graph.StateGraph`
and every caller of it (traces, properties, liveness, Markov chains, export, symmetry) see
the same state ids:

* `ObjectStore` keeps every key as a Python object: a list of keys, a dict from key to id and
  an ``array("q")`` of parents. About 150 bytes a state on the reference model of
  `bench.checker` (the key object, a dict entry, a boxed id, a list slot).
* `FlatStore` keeps no object per state. Keys are laid end to end in one ``bytearray``; an
  open-addressing table of ``int32`` state ids (linear probing, at most half full) indexes
  them by `row_hash` of the key (records: by Python's ``hash``), and a probe confirms a hit
  by comparing the stored bytes (or the decoded key) with the key looked up, so a hash
  collision costs a probe, never a wrong merge. Parents are an ``array("i")``. A
  `protocol.system.System` key is already a packed ``bytes`` vector of fixed width (the
  COLLAPSE-style encoding of the system), so it is stored as is: 46 bytes a state on the
  same model (32 of key, 4 of parent, 8 to 16 of table; ``python -m bench checker``
  measures both stores in one run). The default store (`protocol.checker.bfs.STORE`).

Which keys a `FlatStore` holds flat: ``bytes`` of the width of the first key when the first
key is ``bytes`` (the System case; any other key, such as `protocol.checker.model.OVERFLOW`,
is kept as an object in a small side table), otherwise every key, serialised with pickle into
variable-length records (``array("q")`` offsets). A pickle is not canonical (two equal
frozensets can pickle differently, ``1 == True``), so records are compared by decoding them
and testing ``==``: the dedup semantics are exactly those of a dict (hash, then equality).

The batch look-up `FlatStore.find_many` probes the table for many keys at once with numpy,
and `FlatStore.extend` places many new keys at once; both hash the keys' bytes in numpy
(`row_hash` is chosen so that numpy can: the key as a number modulo a prime, a dot product
of 16-bit limbs), so a batch never makes the key objects' own ``hash``. The breadth-first
search collects the next keys of a run of states (on the safety fast path, and on the full
path with its edges), asks once, and adds the new ones in discovery order with the parents
the one-at-a-time search gives them, so ids, parents, edges and the order in which states
are labelled are the same. One key at a time (`get`, `add`: the reduction's proviso,
callers of ``graph.index``) probes in Python, several times the cost of a dict look-up.
"""

from __future__ import annotations

import pickle
import sys
from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, cast, overload

import numpy as np
import numpy.typing as npt

from protocol.checker.model import Key

__all__ = ["STORES", "FlatStore", "KeyIndex", "KeyList", "ObjectStore", "StateStore", "make_store"]

STORES = ("object", "flat")
"""The names `make_store` accepts."""

_EMPTY = -1
_MIN_SLOTS = 1 << 10
_MAX_STATES = (1 << 31) - 2
"""State ids are ``int32`` in the table and the parent array."""
_REHASH_BLOCK = 1 << 13
_TAIL = 128
"""`FlatStore.find_many` probes in numpy while more keys than this are unresolved."""
_PRIME = 8_589_934_583
"""The largest prime below 2^33: the residue `row_hash` takes of a key read as a number."""
_MIX = 0x9E3779B97F4A7C15
"""2^64 over the golden ratio (Fibonacci hashing): spreads the residue into the top bits."""
_HASH_BLOCK = 1 << 19
"""Bytes of 64-bit limbs `_row_hashes` widens at once."""
_MAX_ROW = 1 << 15
"""Widest key (bytes) hashed by rows: 2^14 limbs of 16 bits times weights below 2^33 sum
below 2^64, so numpy's uint64 arithmetic is exact. Wider keys take Python's ``hash``."""


def row_hash(key: bytes) -> int:
    """The index hash of a flat key: the key read as a little-endian number, modulo a prime
    below 2^33, times `_MIX`, bits 32 to 63 of the 64-bit product. One key at a time here;
    `_row_hashes` computes the same for many keys at once in numpy, from their bytes alone,
    so a batch never makes the key objects' own ``hash``."""
    return ((int.from_bytes(key, "little") % _PRIME * _MIX) >> 32) & 0xFFFFFFFF


def _row_weights(width: int) -> npt.NDArray[np.uint64]:
    """2^(16 k) modulo `_PRIME` for each 16-bit limb k of a key of ``width`` bytes."""
    limbs = (width + 1) // 2
    return np.array([pow(2, 16 * k, _PRIME) for k in range(limbs)], dtype=np.uint64)


def _row_hashes(
    rows: npt.NDArray[np.uint8], weights: npt.NDArray[np.uint64]
) -> npt.NDArray[np.int64]:
    """`row_hash` of every row of bytes (``rows``: n by width, C-contiguous), a block of
    rows at a time (the product widens every 16-bit limb to 64 bits: 512 kB at most)."""
    if rows.shape[1] % 2:  # a zero byte on the high end leaves the number unchanged
        rows = np.hstack([rows, np.zeros((rows.shape[0], 1), dtype=np.uint8)])
    limbs = rows.view("<u2")
    block = max(1, _HASH_BLOCK // (8 * limbs.shape[1]))
    out = np.empty(limbs.shape[0], dtype=np.int64)
    for start in range(0, limbs.shape[0], block):
        residue = (limbs[start : start + block] @ weights) % np.uint64(_PRIME)
        out[start : start + block] = (residue * np.uint64(_MIX)) >> np.uint64(32)
    return out


class StateStore(Protocol):
    """What a `protocol.checker.graph.StateGraph` needs from its store."""

    parent: array[int]

    def __len__(self) -> int: ...

    def add(self, key: Key, parent: int) -> tuple[int, bool]:
        """The id of ``key``, adding it (with ``parent``) when new; and whether it was new."""
        ...

    def get(self, key: Key) -> int | None:
        """The id of ``key``, or None when it was never added."""
        ...

    def key(self, i: int) -> Key:
        """The key of state ``i``."""
        ...

    def stored_bytes(self) -> int:
        """Bytes held by the store's structures."""
        ...


class ObjectStore:
    """The keys as Python objects: a list, a dict from key to id, and parents."""

    name = "object"

    def __init__(self) -> None:
        self.keys: list[Key] = []
        self.index: dict[Key, int] = {}
        self.parent = array("q")

    def __len__(self) -> int:
        return len(self.keys)

    def add(self, key: Key, parent: int) -> tuple[int, bool]:
        found = self.index.get(key)
        if found is not None:
            return found, False
        i = len(self.keys)
        self.index[key] = i
        self.keys.append(key)
        self.parent.append(parent)
        return i, True

    def get(self, key: Key) -> int | None:
        return self.index.get(key)

    def key(self, i: int) -> Key:
        return self.keys[i]

    def stored_bytes(self) -> int:
        total = sys.getsizeof(self.index) + sys.getsizeof(self.keys) + sys.getsizeof(self.parent)
        total += sum(sys.getsizeof(k) for k in self.keys)
        return total + sum(sys.getsizeof(v) for v in self.index.values() if v > 256)


class FlatStore:
    """Keys in one byte array, an open-addressing ``int32`` index, parents in an int array.

    The index hashes flat keys with `row_hash` (batches compute it in numpy from the bytes)
    and records with Python's ``hash``. ``hasher`` replaces both (a test forces collisions
    with a constant one); it must agree with equality as ``hash`` does.
    """

    name = "flat"

    def __init__(self, *, hasher: Callable[[Key], int] | None = None) -> None:
        self._hasher = hasher
        self._hash: Callable[[Key], int] = hash if hasher is None else hasher
        self._weights: npt.NDArray[np.uint64] | None = None  # set: flat keys hashed by rows
        self.data = bytearray()
        self.parent = array("i")
        self._count = 0
        self._slots = _MIN_SLOTS
        self._mask = _MIN_SLOTS - 1
        self._table = array("i", [_EMPTY]) * _MIN_SLOTS
        # Decided by the first key: its width when it is bytes (0: records, pickled).
        self._width: int | None = None
        self._offsets = array("q", [0])  # record mode: record i is data[off[i]:off[i + 1]]
        self._odd: dict[int, Key] = {}  # fixed mode: keys that are not bytes of the width
        self._odd_index: dict[Key, int] = {}

    def __len__(self) -> int:
        return self._count

    # -- reading ---------------------------------------------------------------------------
    def key(self, i: int) -> Key:
        if not 0 <= i < self._count:
            if -self._count <= i < 0:
                i += self._count
            else:
                raise IndexError(f"state {i} out of range (0..{self._count - 1})")
        w = self._width
        if w:
            if self._odd and i in self._odd:
                return self._odd[i]
            return bytes(self.data[i * w : (i + 1) * w])
        off = self._offsets
        return pickle.loads(self.data[off[i] : off[i + 1]])  # type: ignore[no-any-return]

    def keys_between(self, start: int, stop: int) -> list[Key]:
        """The keys of states ``start .. stop - 1`` (one copy of their bytes when every key
        is flat: `uniform`)."""
        w = self._width
        if not (w and not self._odd):
            return [self.key(i) for i in range(start, stop)]
        blob = bytes(self.data[start * w : stop * w])
        return [blob[o : o + w] for o in range(0, len(blob), w)]

    @property
    def uniform(self) -> bool:
        """Whether every stored key is ``bytes`` of one width (none kept aside, no records)."""
        return bool(self._width) and not self._odd

    def _same(self, i: int, key: Key) -> bool:
        w = self._width
        if w:
            return self.data[i * w : (i + 1) * w] == cast(bytes, key)
        off = self._offsets
        return bool(pickle.loads(self.data[off[i] : off[i + 1]]) == key)

    def get(self, key: Key) -> int | None:
        w = self._width
        if w and type(key) is bytes and len(key) == w:  # the common case, inlined
            table, mask, data = self._table, self._mask, self.data
            slot = self._hash(key) & mask
            i = table[slot]
            while i != _EMPTY:
                o = i * w
                if data[o : o + w] == key:
                    return i
                slot = (slot + 1) & mask
                i = table[slot]
            return None
        if w is None:
            return None
        if w:
            return self._odd_index.get(key)
        return self._probe(key)[0]

    def _probe(self, key: Key) -> tuple[int | None, int]:
        """The id of ``key`` (None if absent) and the slot where the probe stopped."""
        table, mask = self._table, self._mask
        slot = self._hash(key) & mask
        while True:
            i = table[slot]
            if i == _EMPTY:
                return None, slot
            if self._same(i, key):
                return i, slot
            slot = (slot + 1) & mask

    # -- adding ----------------------------------------------------------------------------
    def add(self, key: Key, parent: int) -> tuple[int, bool]:
        w = self._width
        if w and type(key) is bytes and len(key) == w:  # the common case, inlined
            table, mask, data = self._table, self._mask, self.data
            slot = self._hash(key) & mask
            i = table[slot]
            while i != _EMPTY:
                o = i * w
                if data[o : o + w] == key:
                    return i, False
                slot = (slot + 1) & mask
                i = table[slot]
            return self._append(key, parent, slot), True
        if w is None:
            self._width = w = len(key) if type(key) is bytes and key else 0
            if w and self._hasher is None and w <= _MAX_ROW:
                self._hash = cast("Callable[[Key], int]", row_hash)
                self._weights = _row_weights(w)
            if w:
                return self.add(key, parent)
        if w:  # not bytes of the width: kept aside
            found = self._odd_index.get(key)
            if found is not None:
                return found, False
            i = self._count
            self._odd_index[key] = i
            self._odd[i] = key
            self._put(bytes(w))
            self.parent.append(parent)
            self._count = i + 1
            self._grow_to(i + 1)
            return i, True
        found, slot = self._probe(key)
        if found is not None:
            return found, False
        return self._append(key, parent, slot), True

    def extend(self, keys: Sequence[Key], parents: Sequence[int]) -> int:
        """Add ``keys``, distinct and known to be absent (`find_many` said so), with their
        ``parents``; the id of the first (ids follow in order)."""
        first = self._count
        w = self._width
        if not w or len(keys) < 16 or not all(type(k) is bytes and len(k) == w for k in keys):
            for key, parent in zip(keys, parents, strict=True):
                self.add(key, parent)
            return first
        count = first + len(keys)
        self._grow_to(count)
        blob = b"".join(keys)  # type: ignore[arg-type]
        self._put(blob)
        self.parent.extend(parents)
        hashes = self._hashes(keys, blob)
        table = np.frombuffer(self._table, dtype=np.int32)
        _place(table, hashes & self._mask, np.arange(first, count, dtype=np.int64), self._mask)
        del table
        self._count = count
        return first

    def extend_rows(self, rows: npt.NDArray[np.uint8], parents: Sequence[int]) -> int:
        """`extend` for flat keys given as the rows of an ``n`` by width ``uint8`` array
        (C-contiguous), distinct and absent; the id of the first."""
        if self._width != rows.shape[1]:
            raise ValueError(f"rows of {rows.shape[1]} bytes in a store of width {self._width}")
        if self._weights is None or rows.shape[0] < 16:
            first = self._count
            for row, parent in zip(rows, parents, strict=True):
                self.add(row.tobytes(), parent)
            return first
        first = self._count
        count = first + rows.shape[0]
        self._grow_to(count)
        self._put(rows.tobytes())
        self.parent.extend(parents)
        hashes = _row_hashes(rows, self._weights)
        table = np.frombuffer(self._table, dtype=np.int32)
        _place(table, hashes & self._mask, np.arange(first, count, dtype=np.int64), self._mask)
        del table
        self._count = count
        return first

    @property
    def width(self) -> int | None:
        """The width of the flat keys (None before the first key, 0 for records)."""
        return self._width

    def truncate(self, count: int) -> None:
        """Forget every state from ``count`` on (an interrupted batch keeps what it labelled)."""
        if count >= self._count:
            return
        w = self._width
        if w:
            self._cut(count * w)
        elif w == 0:
            self._cut(self._offsets[count])
            del self._offsets[count + 1 :]
        del self.parent[count:]
        for i in [i for i in self._odd if i >= count]:
            del self._odd_index[self._odd.pop(i)]
        self._count = count
        self._rehash(self._slots)

    def _append(self, key: Key, parent: int, slot: int) -> int:
        i = self._count
        if self._width:
            self._put(cast(bytes, key))
        else:
            self._put(pickle.dumps(key, protocol=5))
            self._offsets.append(len(self.data))
        self._table[slot] = i
        self.parent.append(parent)
        self._count = i + 1
        if 2 * self._count > self._slots:
            self._grow_to(self._count)
        return i

    def _put(self, blob: bytes) -> None:
        """Append ``blob`` to the keys' bytes. A buffer view of them (`find_many`'s) can
        outlive its call -- a sampling profiler holding the frame, as Dask's workers run one --
        and a bytearray with a view cannot be resized: then the bytes move to a new array and
        the view keeps the old one."""
        try:
            self.data += blob
        except BufferError:
            self.data = self.data + blob

    def _cut(self, size: int) -> None:
        """Keep the first ``size`` bytes of the keys (as `_put`, past a view of them)."""
        try:
            del self.data[size:]
        except BufferError:
            self.data = self.data[:size]

    def _grow_to(self, count: int) -> None:
        """Make room in the table for ``count`` states (at most half full)."""
        if count > _MAX_STATES:
            raise OverflowError(f"a flat store holds at most {_MAX_STATES:,} states")
        slots = self._slots
        while 2 * count > slots:
            slots *= 2
        if slots != self._slots:
            self._rehash(slots)

    def _rehash(self, slots: int) -> None:
        """Rebuild the table with ``slots`` slots from the stored keys, a block at a time (so
        the keys made to hash them never all exist at once)."""
        mask = slots - 1
        self._table = array("i", [_EMPTY]) * slots
        self._slots, self._mask = slots, mask
        table = np.frombuffer(self._table, dtype=np.int32)
        w = self._width
        for start in range(0, self._count, _REHASH_BLOCK):
            stop = min(self._count, start + _REHASH_BLOCK)
            if w and not self._odd:
                blob = bytes(self.data[start * w : stop * w])
                ids = list(range(start, stop))
                keys: list[Key] = (
                    [] if self._weights is not None else self.keys_between(start, stop)
                )
            else:
                ids = [i for i in range(start, stop) if i not in self._odd]
                keys = [self.key(i) for i in ids]
                blob = b"".join(keys) if w else b""  # type: ignore[arg-type]
            hashes = self._hashes(keys, blob)
            _place(table, hashes & mask, np.array(ids, dtype=np.int64), mask)
        del table

    # -- many at once ----------------------------------------------------------------------
    def find_many(self, keys: Sequence[Key]) -> npt.NDArray[np.int64]:
        """The id of each key, or -1 for a key not stored (numpy probes on bytes keys)."""
        w = self._width
        if not w or len(keys) < 16:
            return np.array([_EMPTY if (j := self.get(k)) is None else j for k in keys], np.int64)
        if set(map(type, keys)) != {bytes} or set(map(len, cast("list[bytes]", keys))) != {w}:
            flat = [type(k) is bytes and len(k) == w for k in keys]
            out = np.full(len(keys), _EMPTY, dtype=np.int64)
            where = np.flatnonzero(flat)
            out[where] = self.find_many([keys[n] for n in where.tolist()])
            for n, (k, f) in enumerate(zip(keys, flat, strict=True)):
                if not f:
                    out[n] = self._odd_index.get(k, _EMPTY)
            return out
        n = len(keys)
        blob = b"".join(keys)  # type: ignore[arg-type]
        return self._find(
            np.frombuffer(blob, dtype=np.uint8).reshape(n, w), self._hashes(keys, blob)
        )

    def find_rows(self, rows: npt.NDArray[np.uint8]) -> npt.NDArray[np.int64]:
        """`find_many` for flat keys given as the rows of an ``n`` by width ``uint8`` array
        (C-contiguous): no key object is made (the numpy core, `protocol.checker.frontier`).
        The store must hold flat keys of that width (`width`)."""
        if self._width != rows.shape[1]:
            raise ValueError(f"rows of {rows.shape[1]} bytes in a store of width {self._width}")
        if self._weights is None or rows.shape[0] < 16:
            return self.find_many([r.tobytes() for r in rows])
        rows = np.ascontiguousarray(rows)
        return self._find(rows, _row_hashes(rows, self._weights))

    def _find(
        self, rows: npt.NDArray[np.uint8], hashes: npt.NDArray[np.int64]
    ) -> npt.NDArray[np.int64]:
        """The ids of flat keys ``rows`` (n by width bytes) whose index hashes are ``hashes``."""
        n, w = rows.shape
        query = _words(rows)
        table = np.frombuffer(self._table, dtype=np.int32)
        stored = _words(np.frombuffer(self.data, dtype=np.uint8).reshape(-1, w))
        result = np.full(n, _EMPTY, dtype=np.int64)
        pending = np.arange(n)
        slot = hashes & self._mask
        while pending.size > _TAIL:
            ids = np.take(table, slot)
            full = ids != _EMPTY
            if not full.all():
                pending, ids, slot = pending[full], ids[full], slot[full]
            same = _same_rows(stored, ids, query, pending)
            result[pending[same]] = ids[same]
            differ = ~same
            pending, slot = pending[differ], (slot[differ] + 1) & self._mask
        del table, stored
        # The last few keys of long probe chains, one at a time (cheaper than numpy calls).
        for k, at in zip(pending.tolist(), slot.tolist(), strict=True):
            result[k] = self._probe_fixed(rows[k].tobytes(), at)
        return result

    def _probe_fixed(self, key: bytes, slot: int) -> int:
        """The id of ``key`` (bytes of the width), probing from ``slot`` on; -1 if absent."""
        table, mask, data, w = self._table, self._mask, self.data, cast(int, self._width)
        i = table[slot]
        while i != _EMPTY:
            o = i * w
            if data[o : o + w] == key:
                return i
            slot = (slot + 1) & mask
            i = table[slot]
        return _EMPTY

    def _hashes(self, keys: Sequence[Key], blob: bytes) -> npt.NDArray[np.int64]:
        """The index hash of each of some flat keys: from ``blob`` (their bytes end to end)
        when keys are hashed by rows (then ``keys`` may be empty), else from ``keys``."""
        if self._weights is not None:
            rows = np.frombuffer(blob, dtype=np.uint8).reshape(-1, cast(int, self._width))
            return _row_hashes(rows, self._weights)
        return np.fromiter(map(self._hash, keys), np.int64, len(keys))

    # -- accounting ------------------------------------------------------------------------
    def stored_bytes(self) -> int:
        total = sys.getsizeof(self.data) + sys.getsizeof(self.parent) + sys.getsizeof(self._table)
        total += sys.getsizeof(self._offsets)
        if self._odd:
            total += sys.getsizeof(self._odd) + sys.getsizeof(self._odd_index)
            total += sum(sys.getsizeof(k) for k in self._odd.values())
        return total


def _words(raw: npt.NDArray[np.uint8]) -> npt.NDArray[Any]:
    """Rows of bytes as rows of 8-byte words when the width allows (else the bytes)."""
    return raw.view(np.uint64) if raw.shape[1] % 8 == 0 else raw


def _columns(rows: npt.NDArray[Any]) -> list[npt.NDArray[Any]]:
    """The columns to compare of some gathered `_words` rows: 8-byte words, the last one
    overlapping the one before when the width is not a multiple of 8 (unaligned views; a
    void dtype compares many times slower), single bytes below 8."""
    n, w = rows.shape
    if rows.dtype == np.uint64 or w < 8:
        return [rows[:, c] for c in range(w)]
    offsets = [*range(0, w - 7, 8), w - 8]
    if n == 0:
        return [np.zeros(0, dtype=np.uint64) for _ in offsets]
    flat = rows.reshape(-1)
    return [np.ndarray((n,), dtype=np.uint64, buffer=flat, offset=o, strides=(w,)) for o in offsets]


def _same_rows(
    stored: npt.NDArray[Any],
    ids: npt.NDArray[np.integer[Any]],
    query: npt.NDArray[Any],
    rows: npt.NDArray[np.integer[Any]],
) -> npt.NDArray[np.bool_]:
    """Whether stored row ``ids[k]`` equals query row ``rows[k]``, for every k (both as
    `_words`; gathered first, so numpy copies only the rows it compares)."""
    a = _columns(np.take(stored, ids, axis=0))
    b = _columns(np.take(query, rows, axis=0))
    same: npt.NDArray[np.bool_] = a[0] == b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        same &= x == y
    return same


def _place(
    table: npt.NDArray[np.int32], slot: npt.NDArray[np.int64], ids: npt.NDArray[np.int64], mask: int
) -> None:
    """Put ``ids`` in ``table`` from their home ``slot``s on, linear probing, vectorised (the
    last few, of the longest chains, one at a time)."""
    while ids.size > _TAIL:
        free = np.flatnonzero(table[slot] == _EMPTY)
        # Of the ids wanting one free slot, one takes it: written in reverse, so the lowest
        # (insertion order) is written last and wins; read back to see which did.
        table[slot[free[::-1]]] = ids[free[::-1]]
        rest = np.ones(ids.size, dtype=bool)
        rest[free[table[slot[free]] == ids[free]]] = False
        ids, slot = ids[rest], (slot[rest] + 1) & mask
    for i, home in zip(ids.tolist(), slot.tolist(), strict=True):
        at = home
        while table[at] != _EMPTY:
            at = (at + 1) & mask
        table[at] = i


class KeyList(Sequence[Key]):
    """The keys of a store as a read-only sequence, ``graph.keys[i]`` (decoded on access)."""

    def __init__(self, store: StateStore) -> None:
        self._store = store

    def __len__(self) -> int:
        return len(self._store)

    @overload
    def __getitem__(self, i: int) -> Key: ...

    @overload
    def __getitem__(self, i: slice) -> list[Key]: ...

    def __getitem__(self, i: int | slice) -> Key | list[Key]:
        if isinstance(i, slice):
            return [self._store.key(j) for j in range(*i.indices(len(self._store)))]
        return self._store.key(i)

    def __iter__(self) -> Iterator[Key]:
        key = self._store.key
        for i in range(len(self._store)):
            yield key(i)


class KeyIndex:
    """Key to id of a store, as much of a read-only dict as callers use."""

    def __init__(self, store: StateStore) -> None:
        self._store = store

    def __len__(self) -> int:
        return len(self._store)

    def get(self, key: Key, default: int | None = None) -> int | None:
        found = self._store.get(key)
        return default if found is None else found

    def __getitem__(self, key: Key) -> int:
        found = self._store.get(key)
        if found is None:
            raise KeyError(key)
        return found

    def __contains__(self, key: object) -> bool:
        try:
            return self._store.get(key) is not None
        except TypeError:  # unhashable: never a key
            return False


def make_store(name: str) -> ObjectStore | FlatStore:
    """The store called ``name`` (one of `STORES`)."""
    if name == "object":
        return ObjectStore()
    if name == "flat":
        return FlatStore()
    raise ValueError(f"unknown state store {name!r} (have: {', '.join(STORES)})")
