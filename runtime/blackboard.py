"""The per-robot blackboard (thesis §5.1): timestamped local and global variables.

Every value carries the time it was written, so rules can test recency (``age(x)``).
Setting a *global* variable queues it for broadcast to team mates; the engine drains the
queue (:meth:`Blackboard.drain_outbox`) onto the radio, and receivers store the value at
:func:`peer_key` ``(sender, key)`` with the sender's stamp. The §5.3 synchronisation
variables (``current.commitment*``, ``<commitment>.<role>`` and ``<commitment>.<role>.state``)
are written here by the relational layer when they change; on the air they travel as the
protocol's sync message (``runtime.commitment.SyncMsg``), sent on change plus keep-alive. There is one blackboard per robot and never a
shared or class-level one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple


def peer_key(sender: str, key: str) -> str:
    """Where a team mate's global variable ``key`` lands in a receiver's blackboard."""
    return f"{key}@{sender}"


class Entry(NamedTuple):
    value: Any
    stamp: float


_new_entry = tuple.__new__  # an Entry from a (value, stamp) tuple, no Python-level __new__


class Blackboard:
    """A robot's world model: ``key -> (value, timestamp)``."""

    __slots__ = ("_data", "_global_keys", "_outbox", "owner")

    def __init__(self, owner: str) -> None:
        self.owner = owner
        # plain (value, stamp) tuples: the cheapest write; entry() wraps one as an Entry
        self._data: dict[str, tuple[Any, float]] = {}
        self._global_keys: set[str] = set()
        self._outbox: list[tuple[str, Any, float]] = []

    def declare_global(self, key: str) -> None:
        """Mark ``key`` as global: every later ``set`` of it is queued for broadcast."""
        self._global_keys.add(key)

    def set(self, key: str, value: Any, stamp: float) -> None:
        """Write ``value`` at time ``stamp`` (queued for broadcast if ``key`` is global)."""
        self._data[key] = (value, stamp)
        if key in self._global_keys:
            self._outbox.append((key, value, stamp))

    def set_many(self, items: Mapping[str, Any], stamp: float) -> None:
        """``set`` every ``key: value`` of ``items`` with one stamp (sensing's bulk write)."""
        data, glob = self._data, self._global_keys
        for key, value in items.items():
            data[key] = (value, stamp)
            if key in glob:
                self._outbox.append((key, value, stamp))

    def update(self, entries: Mapping[str, tuple[Any, float]]) -> None:
        """Write many ``key: (value, stamp)`` entries at once, in their order: what
        ``set`` does for each, in one dict update (a world's bulk write per tick)."""
        self._data.update(entries)
        for key in self._global_keys:  # few: test them, not every entry
            if key in entries:
                glob = self._global_keys
                for k, (value, stamp) in entries.items():  # queued in the entries' order
                    if k in glob:
                        self._outbox.append((k, value, stamp))
                return

    def get(self, key: str, default: Any = None) -> Any:
        entry = self._data.get(key)
        return default if entry is None else entry[0]

    def entry(self, key: str) -> Entry | None:
        """The value with its stamp, or None if never written."""
        e = self._data.get(key)
        return None if e is None else _new_entry(Entry, e)

    def age(self, key: str, now: float) -> float:
        """Seconds since ``key`` was written; ``inf`` if never."""
        entry = self._data.get(key)
        return float("inf") if entry is None else now - entry[1]

    def __contains__(self, key: str) -> bool:
        return key in self._data

    def drain_outbox(self) -> list[tuple[str, Any, float]]:
        out, self._outbox = self._outbox, []
        return out

    def snapshot(self) -> dict[str, Any]:
        return {k: e[0] for k, e in self._data.items()}

    def entries(self) -> Mapping[str, tuple[Any, float]]:
        """Every entry as ``key -> (value, stamp)``: the blackboard's own mapping, not a
        copy, and the same mapping for the blackboard's life (a reader that encodes it
        at once, like the MCAP log, skips the :meth:`snapshot` a copy costs). Read it;
        never change it."""
        return self._data
