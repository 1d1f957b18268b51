"""The flat state store (`protocol.checker.store.FlatStore`) and the object store agree.

Explored with either store, every model gives the same states in the same order, the same
parents, transitions, depth, terminal states, labels and discoveries (statuses and traces),
on the safety fast path (where the flat store looks next keys up in batches), on the full
path with edges, with symmetry, with partial-order reduction and under every ``max_states``
bound. Whole checks (liveness included) agree too. A degenerate hash that makes every key
collide merges nothing; records of non-bytes keys round-trip exactly and dedupe as a dict
does (hash, then equality).
"""

from __future__ import annotations

import enum
import random
from collections.abc import Callable, Hashable
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from protocol.checker import Bounds, Symmetry, always, check, explore
from protocol.checker import bfs as bfs_module
from protocol.checker import graph as graph_module
from protocol.checker.bfs import Exploration
from protocol.checker.model import OVERFLOW
from protocol.checker.properties import Property, deadlock, eventually
from protocol.checker.store import FlatStore, ObjectStore, make_store
from protocol.system import System
from tests.quality.graphs import GraphModel, sure
from tests.quality.test_partial_order import build

MODELS = [
    "election -n 3",
    "election -n 3 --variant no-rounds-non-fifo",
    "loop -n 3",
    "loop -n 4",
    "election -n 4",
    "token-ring -n 3 --variant duplicating",
    "mutex",
    "coins -n 3",
    "ringsize -n 3",
    "election -n 3 --network unordered",
    "token-ring -n 4",
    "flip ring",
]


def summary(exp: Exploration) -> dict[str, Any]:
    """Everything an exploration found, by state id."""
    graph = exp.graph
    return {
        "keys": list(graph.keys),
        "parents": list(graph.parent),
        "initial": list(graph.initial),
        "transitions": exp.transitions,
        "depth": exp.depth,
        "complete": exp.complete,
        "stopped": exp.stopped,
        "terminal": list(exp.terminal),
        "labels": {name: bytes(v) for name, v in exp.labels.items()},
        "edges": (
            list(graph.edge_start),
            list(graph.edge_dst),
            list(graph.edge_action),
            list(graph.edge_class),
            list(graph.edge_prob),
        ),
        "numbered": (list(graph.class_values), list(graph.prob_values)),
        "discoveries": {
            name: (d.status, d.detail, None if d.trace is None else list(d.trace.keys))
            for name, d in exp.discoveries.items()
        },
    }


def both(explore_with: Callable[[str], Exploration]) -> dict[str, Any]:
    """The summary of an exploration, asserted equal under both stores."""
    old, new = explore_with("object"), explore_with("flat")
    assert isinstance(old.graph.store, ObjectStore) and isinstance(new.graph.store, FlatStore)
    found = summary(old)
    assert summary(new) == found
    for i, key in enumerate(found["keys"]):
        assert new.graph.index[key] == old.graph.index[key] == i
    return found


@pytest.mark.parametrize("argv", MODELS)
def test_the_stores_agree_on_the_fast_path(argv: str) -> None:
    system, props = flip_ring() if argv == "flip ring" else build(argv)
    found = both(lambda store: explore(system, props, store=store))
    assert len(found["keys"]) > 5


@pytest.mark.parametrize("argv", MODELS[:4])
def test_the_stores_agree_with_edges_symmetry_and_reduction(argv: str) -> None:
    from protocol.checker.por import PartialOrder

    system, props = build(argv)
    both(lambda store: explore(system, props, edges=True, store=store))
    sym = Symmetry(system)
    both(lambda store: explore(system, props, symmetry=sym, store=store))
    por = PartialOrder(system, props)
    both(lambda store: explore(system, props, reduction=por, store=store))


def flip_ring() -> tuple[System, list[Property]]:
    """The reference model of `bench.checker` on 4 modules: 20,736 states in wide levels."""
    from bench.checker import Flip
    from protocol.network import Network, Overflow
    from specs.toys import ring

    system = System(ring(4), Flip(), network=Network(capacity=1, overflow=Overflow.DROP))
    return system, [always("bits", lambda v: all(s[0] in (0, 1) for s in v.modules))]


@pytest.mark.parametrize("argv", ["election -n 3", "loop -n 3", "flip ring"])
def test_the_stores_agree_under_every_state_bound(argv: str) -> None:
    system, props = flip_ring() if argv == "flip ring" else build(argv)
    full = len(explore(system, props, store="object").graph)
    limits = [1, 2, 3, 5, 17, 100, 1000, 4095, 4096, 4097, 5000, 8191, 12345, 20000]
    for limit in [*(n for n in limits if n < full), full - 1, full, full + 1]:
        found = both(bounded(system, props, Bounds(max_states=limit)))
        assert len(found["keys"]) == min(len(found["keys"]), full)
        assert found["complete"] == (found["stopped"] is None)
    for depth in [1, 2, 5]:
        both(bounded(system, props, Bounds(max_depth=depth)))


def bounded(
    system: System, props: list[Property], bounds: Bounds, *, edges: bool | None = None
) -> Callable[[str], Exploration]:
    """An exploration of ``system`` under ``bounds``, with the store named."""
    return lambda store: explore(system, props, bounds=bounds, edges=edges, store=store)


@pytest.mark.parametrize("argv", ["election -n 3", "flip ring"])
def test_the_stores_agree_with_edges_under_state_bounds(argv: str) -> None:
    """The full path keeps edges and expands runs in a batch too: a bound stops both stores
    before the same state, with the same edges recorded (every expanded state closed)."""
    system, props = flip_ring() if argv == "flip ring" else build(argv)
    full = len(explore(system, props, edges=True, store="object").graph)
    for limit in [1, 2, 17, 1000, 2049, 4097, full - 1, full, full + 1]:
        found = both(bounded(system, props, Bounds(max_states=limit), edges=True))
        starts, targets = found["edges"][0], found["edges"][1]
        assert starts[0] == 0 and starts[-1] == len(targets)
        assert all(0 <= t < len(found["keys"]) for t in targets)
    assert found["complete"] and len(starts) - 1 == len(found["keys"]) and len(targets) > 500


@pytest.mark.parametrize("argv", ["election -n 3", "loop -n 3", "mutex", "token-ring -n 3"])
def test_whole_checks_agree(argv: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """`check` with a liveness phase (a lasso to find), the default store switched both ways."""
    system, props = build(argv)
    props = [*props, eventually("never", lambda v: False), deadlock("stuck", lambda v: True)]
    results = []
    for store in ("object", "flat"):
        monkeypatch.setattr(bfs_module, "STORE", store)
        result = check(system, props)
        assert result.exploration is not None
        results.append((summary(result.exploration), result.summary()))
    (old, old_report), (new, new_report) = results
    assert old == new
    timing = ("seconds", "states_per_second", "peak_rss_mb", "bytes_per_state")
    for key in timing:
        del old_report[key], new_report[key]
    assert old_report == new_report
    assert old_report["properties"]["never"]["status"] == "violated"


def test_toy_graphs_agree_with_liveness(monkeypatch: pytest.MonkeyPatch) -> None:
    half = Fraction(1, 2)
    model = GraphModel(
        {
            0: [("a", "a", sure(1)), ("b", None, [(half, 2), (half, 3)])],
            1: [("a", "a", sure(0))],
            2: [("c", "c", sure(2))],
            3: [("a", "a", sure(1)), ("c", "c", sure(3))],
        }
    )
    props = [always("not 3", lambda v: v != 3), eventually("reaches 2", lambda v: v == 2)]
    found = both(lambda store: explore(model, props, store=store))
    assert found["keys"] == [0, 1, 2, 3]
    for store in ("object", "flat"):
        monkeypatch.setattr(bfs_module, "STORE", store)
        result = check(model, props)
        assert [d.status for d in result.discoveries.values()] == ["violated", "violated"]


# -- collisions --------------------------------------------------------------------------------
def test_a_constant_hash_merges_nothing() -> None:
    store = FlatStore(hasher=lambda k: 0)
    keys = [bytes([i % 7, i // 7, 0, 1]) for i in range(300)]
    for n, key in enumerate(keys):
        assert store.add(key, n - 1) == (n, True)
    for n, key in enumerate(keys):
        assert store.add(key, 99) == (n, False)
        assert store.get(key) == n
        assert store.key(n) == key
    assert store.get(bytes(4)) is None
    assert list(store.find_many([*keys[::-1], b"\xff\xff\xff\xff"])) == [*range(299, -1, -1), -1]
    more = [bytes([i % 7, i // 7, 1, 1]) for i in range(40)]
    assert list(store.find_many(more)) == [-1] * 40
    assert store.extend(more, list(range(40))) == 300
    assert [store.get(k) for k in keys + more] == list(range(340))
    assert list(store.parent) == [*range(-1, 299), *range(40)]


def test_an_exploration_with_colliding_hashes_agrees(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every key hashed into one of four values: long probe chains, nothing merged."""

    def weak(name: str) -> ObjectStore | FlatStore:
        return FlatStore(hasher=lambda k: hash(k) & 3) if name == "flat" else make_store(name)

    monkeypatch.setattr(graph_module, "make_store", weak)
    system, props = build("election -n 3")
    found = both(lambda store: explore(system, props, store=store))
    assert len(found["keys"]) == len(explore(system, props, store="object").graph)


@pytest.mark.parametrize("width", [1, 2, 3, 7, 8, 9, 16, 31, 32, 33, 100])
def test_batches_and_single_keys_hash_alike(width: int) -> None:
    """Keys placed one at a time (hashed in Python) are found by a batch (hashed in numpy
    from the bytes), and keys placed by a batch are found one at a time, at every width."""
    rng = random.Random(width)
    keys = list(dict.fromkeys(rng.randbytes(width) for _ in range(600)))
    half = len(keys) // 2
    store = FlatStore()
    for n, key in enumerate(keys[:half]):
        assert store.add(key, n) == (n, True)
    found = store.find_many(keys)
    assert list(found) == [*range(half), *[-1] * (len(keys) - half)]
    assert store.extend(keys[half:], [0] * (len(keys) - half)) == half
    assert [store.get(k) for k in keys] == list(range(len(keys)))
    assert list(store.find_many(keys[::-1])) == list(range(len(keys)))[::-1]
    assert store.keys_between(0, len(keys)) == keys


def test_the_table_grows_and_truncates() -> None:
    store = FlatStore()
    keys = [i.to_bytes(3, "little") for i in range(5000)]
    assert store.extend(keys[:20], [0] * 20) == 0  # the first batch decides the width
    for key in keys[20:3000]:
        store.add(key, 1)
    store.extend(keys[3000:], [2] * 2000)
    assert [store.get(k) for k in keys] == list(range(5000))
    assert store.add(OVERFLOW, 7) == (5000, True)  # an odd key: kept aside
    assert store.add(b"longer key", 8) == (5001, True)
    assert list(store.find_many([OVERFLOW, keys[4], b"longer key", b"new"] * 5))[:4] == [
        5000,
        4,
        5001,
        -1,
    ]
    store.truncate(2500)
    assert len(store) == 2500 and len(store.parent) == 2500
    assert [store.get(k) for k in keys[2495:2505]] == [*range(2495, 2500), *[None] * 5]
    assert store.get(OVERFLOW) is None
    assert store.add(keys[4000], 3) == (2500, True)
    assert store.key(2500) == keys[4000] and store.key(-1) == keys[4000]


@pytest.mark.parametrize("width", [3, 0], ids=["flat keys", "records"])
def test_a_view_of_the_keys_that_outlives_its_call_blocks_no_resize(width: int) -> None:
    """A buffer view of the store's bytes that lingers (a sampling profiler holding
    `find_many`'s frame, as Dask's workers run one) made the next append or truncation fail
    with ``BufferError: Existing exports of data`` (one cell of the AC sweep); each resize
    now moves the bytes to a new array instead, and the store stays right."""
    import numpy as np

    store = FlatStore()
    keys: list[Any] = (
        [i.to_bytes(3, "little") for i in range(600)] if width else [(i, "r") for i in range(600)]
    )
    store.extend(keys[:100], [0] * 100)
    views = [np.frombuffer(store.data, dtype=np.uint8)]  # as find_many's, kept alive
    store.add(keys[100], 1)  # one at a time
    views.append(np.frombuffer(store.data, dtype=np.uint8))
    store.extend(keys[101:500], [2] * 399)  # a batch
    views.append(np.frombuffer(store.data, dtype=np.uint8))
    store.truncate(300)
    views.append(np.frombuffer(store.data, dtype=np.uint8))
    store.extend(keys[300:600], [3] * 300)
    assert [store.get(k) for k in keys] == list(range(600))
    assert [store.key(i) for i in (0, 100, 299, 300, 599)] == [
        keys[i] for i in (0, 100, 299, 300, 599)
    ]
    assert list(store.find_many(keys[290:310])) == list(range(290, 310))
    assert len(views[0]) < len(views[2])  # the views still see the bytes they were made of


# -- records -----------------------------------------------------------------------------------
class Colour(enum.Enum):
    RED = 1
    BLUE = 2


def test_records_round_trip_and_dedupe_as_a_dict() -> None:
    a = frozenset({1, 9, 17})  # colliding small ints: iteration order depends on insertion
    b = frozenset([17, 9, 1])
    keys: list[Hashable] = [
        (0, 1, 2),
        ((0, (1, None)), "x"),
        Colour.RED,
        (Colour.BLUE, frozenset({Colour.RED})),
        a,
        b,
        Fraction(1, 3),
        None,
        1,
        True,
        1.0,
        b"raw",
        (b"", -(2**70)),
        "",
    ]
    store, index = FlatStore(), ObjectStore()
    for key in keys:
        assert store.add(key, 0) == index.add(key, 0)
    assert len(store) == len(index)
    for i, key in enumerate(index.keys):
        back = store.key(i)
        assert back == key and type(back) is type(key)
        assert store.get(key) == i
    assert store.get(frozenset({9, 17, 1})) == index.get(a)
    assert store.get(True) == store.get(1) == store.get(1.0)  # 1 == True == 1.0, as a dict
    assert store.get((0, 1, 3)) is None
    found = store.find_many([*keys, "absent"] * 2)
    assert list(found) == [index.index.get(k, -1) for k in [*keys, "absent"] * 2]


def test_flat_bytes_keys_take_less_room() -> None:
    system, props = build("election -n 3")
    old = explore(system, props, store="object").graph
    new = explore(system, props, store="flat").graph
    assert new.stored_bytes() < old.stored_bytes() / 2


def test_an_all_zero_key_is_never_the_placeholder_of_a_key_kept_aside() -> None:
    """A key kept aside (`OVERFLOW`) holds a row of zero bytes in the store's data, but no slot
    of its index: a genuine all-zero key is absent before it is added, then its own state,
    through every look-up and across a rehash (a doubt raised in review, checked)."""
    store = FlatStore()
    store.add(b"\x01" * 8, -1)
    kept, _ = store.add(OVERFLOW, 0)
    zero = bytes(8)
    assert store.get(zero) is None
    assert store.find_many([zero] * 20).tolist() == [-1] * 20
    assert store.find_rows(np.zeros((20, 8), dtype=np.uint8)).tolist() == [-1] * 20
    own, new = store.add(zero, 0)
    assert new and own != kept
    for k in range(3000):  # several doublings: the index is rebuilt from the data
        store.add((k + 2).to_bytes(8, "little"), 0)
    assert store.get(zero) == own and store.get(OVERFLOW) == kept
    assert store.find_many([zero] * 20).tolist() == [own] * 20
    assert store.find_rows(np.zeros((20, 8), dtype=np.uint8)).tolist() == [own] * 20
