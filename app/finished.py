"""Answers about finished jobs, kept in memory by each API process.

A job in a terminal state (successful, failed, dismissed; `app.models.TERMINAL_STATUSES`) never
changes again: every transition out of `accepted` or `running` is final (app/queue.py), and results
are written once with the job's last status. So its status document and its results document can be
answered from memory after the first read, without a database round trip: these reads dominate
under load (a results page, a status poll of a finished case), and the database read plus its thread
hop was most of a request's ~5 ms of CPU on a 2-core VM (app/README.md, load figures).

Keys carry the owner, so an answer is only ever replayed to the owner it was read for. Bounded by
bytes, least recently used first out. Per process: nothing to invalidate, since nothing it holds can
become wrong.
"""
from __future__ import annotations

import threading
from collections import OrderedDict

from app.models import TERMINAL_STATUSES

DEFAULT_MAX_BYTES = 32 << 20


class FinishedAnswers:
    def __init__(self, max_bytes: int = DEFAULT_MAX_BYTES):
        self.max_bytes = max_bytes
        self._items: OrderedDict[tuple, bytes] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, key: tuple) -> bytes | None:
        with self._lock:
            body = self._items.get(key)
            if body is not None:
                self._items.move_to_end(key)
            return body

    def put(self, key: tuple, status: str, body: bytes) -> None:
        """Keep `body` if the job it describes is finished (`status`) and it fits."""
        if status not in TERMINAL_STATUSES or len(body) > self.max_bytes // 4:
            return
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= len(old)
            self._items[key] = body
            self._bytes += len(body)
            while self._bytes > self.max_bytes:
                _, dropped = self._items.popitem(last=False)
                self._bytes -= len(dropped)

    def __len__(self) -> int:
        return len(self._items)
