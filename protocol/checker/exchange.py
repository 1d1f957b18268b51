"""How a worker of the parallel search swaps its buckets of next keys with the others.

`PipeExchange` sends them through one duplex pipe per pair of workers; `ShmExchange` writes
each into a `multiprocessing.shared_memory` segment and sends its name. Both take and give
``{worker: bytes}`` (`protocol.checker.partition.Worker` frames the bytes).
"""

from __future__ import annotations

import os
import threading
from multiprocessing import shared_memory
from multiprocessing.connection import Connection, wait

__all__ = ["PipeExchange", "ShmExchange"]


class PipeExchange:
    """Buckets swapped through one duplex pipe per pair of workers: a thread sends every
    outgoing bucket while the worker reads the incoming ones as they come (no pair can
    block on each other: readers never write, the writer never reads)."""

    def __init__(self, peers: dict[int, Connection]) -> None:
        self.peers = peers

    def swap(self, out: dict[int, bytes]) -> dict[int, bytes]:
        failed: list[BaseException] = []

        def send() -> None:
            try:
                for j, conn in self.peers.items():
                    conn.send_bytes(out[j])
            except BaseException as err:  # reported by the reader below
                failed.append(err)

        sender = threading.Thread(target=send, daemon=True)
        sender.start()
        got: dict[int, bytes] = {}
        by_conn = {conn: j for j, conn in self.peers.items()}
        while len(got) < len(self.peers):
            for conn in wait([c for c, j in by_conn.items() if j not in got]):
                assert isinstance(conn, Connection)
                got[by_conn[conn]] = conn.recv_bytes()
        sender.join()
        if failed:
            raise failed[0]
        return got


class ShmExchange:
    """Buckets swapped through `multiprocessing.shared_memory`: each outgoing bucket is
    written into a new segment whose name (and size) goes through the pair's pipe; the
    reader copies it out and unlinks it. Names start with ``prefix`` (the coordinator
    removes any left behind by a worker that died)."""

    def __init__(self, peers: dict[int, Connection], prefix: str) -> None:
        self.peers, self.prefix, self.count = peers, prefix, 0

    def swap(self, out: dict[int, bytes]) -> dict[int, bytes]:
        me = os.getpid()
        for j, conn in self.peers.items():
            blob = out[j]
            self.count += 1
            name = f"{self.prefix}{me}_{self.count}"
            seg = shared_memory.SharedMemory(name=name, create=True, size=max(1, len(blob)))
            _untrack(seg)
            seg.buf[: len(blob)] = blob  # type: ignore[index]
            seg.close()
            conn.send((name, len(blob)))  # a few bytes: never fills the pipe
        got: dict[int, bytes] = {}
        for j, conn in self.peers.items():
            name, size = conn.recv()
            seg = shared_memory.SharedMemory(name=name)
            got[j] = bytes(seg.buf[:size])  # type: ignore[index]
            seg.close()
            seg.unlink()  # (3.11 tracks a segment it attaches: unlink() forgets it again)
        return got


def _untrack(seg: shared_memory.SharedMemory) -> None:
    """Keep Python 3.11's resource tracker off a segment (it would unlink it, or warn, when
    the process that opened it exits; the reader unlinks it)."""
    from multiprocessing import resource_tracker

    resource_tracker.unregister(seg._name, "shared_memory")  # type: ignore[attr-defined]
