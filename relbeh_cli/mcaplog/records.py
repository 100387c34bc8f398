"""A lean MCAP record writer: :class:`Writer` is mcap's writer with the per-message
work packed into one ``struct`` call (the same bytes as the library's)."""

from __future__ import annotations

import struct
from collections.abc import Sequence
from itertools import chain
from typing import Any

from mcap.records import MessageIndex
from mcap.writer import Writer as _LibraryWriter

_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, two times
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, record length, channel, entries' length


class Index(MessageIndex):
    """A chunk's message index for one channel, written in one ``struct`` pack (the
    library writes two calls per message): the same bytes."""

    def write(self, stream: Any) -> None:
        n = len(self.records)
        stream.write(_INDEX_HEAD.pack(0x07, 6 + 16 * n, self.channel_id, 16 * n))
        stream.write(struct.pack(f"<{2 * n}Q", *chain.from_iterable(self.records)))


class Writer(_LibraryWriter):
    """mcap's :class:`~mcap.writer.Writer` with a lean :meth:`add_message`: the same
    record, statistics, chunk index and chunking as the library's, in one ``struct`` pack
    instead of a record object and six writes per message (a log of a run adds one
    message per robot per tick, so this is most of the log's cost). The records of the
    chunk being built are held in a list and put into its buffer in one write when the
    chunk is full (or before the library touches the chunk): a write a tick grew the
    buffer by an eighth at a time, copying it each time.

    It keeps the library's own private state (name-mangled ``_Writer__*``, as of mcap
    1.x); if that ever changes shape, :meth:`add_message` falls back to the library's."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._held: list[bytes] = []  # records of the chunk not yet in its buffer
        self._held_end = 0  # the chunk's length with them (when any are held)

    def _spill(self) -> None:
        """Put the held records into the chunk's buffer."""
        if self._held:
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            cb.record_writer._buffer.write(b"".join(self._held))
            self._held.clear()

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        self._spill()
        return super().register_schema(name, encoding, data)

    def register_channel(self, *args: Any, **kwargs: Any) -> int:
        self._spill()
        return super().register_channel(*args, **kwargs)

    def flush(self) -> None:
        self._spill()
        super().flush()

    def finish(self) -> None:
        self._spill()
        super().finish()

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        if publish_time != log_time or sequence:  # pragma: no cover - relbeh writes neither
            self._spill()
            super().add_message(channel_id, log_time, data, publish_time, sequence)
            return
        self.add_messages(log_time, ((channel_id, data),))

    def add_messages(self, log_time: int, messages: Sequence[tuple[int, bytes]]) -> None:
        """Messages ``(channel, data)`` all logged (and published) at ``log_time``, in
        their order: what :meth:`add_message` of each writes, the bookkeeping once."""
        try:
            st = self._Writer__statistics  # type: ignore[attr-defined]
            cb = self._Writer__chunk_builder  # type: ignore[attr-defined]
            buf = cb.record_writer._buffer
            limit = self._Writer__chunk_size  # type: ignore[attr-defined]
        except AttributeError:  # pragma: no cover - another mcap: the library's way
            for channel_id, data in messages:
                super().add_message(channel_id, log_time, data, log_time, 0)
            return
        if not messages:  # no message: no time in the statistics either
            return
        if st.message_count == 0 or log_time < st.message_start_time:
            st.message_start_time = log_time
        if log_time > st.message_end_time:
            st.message_end_time = log_time
        if cb.num_messages == 0 or log_time < cb.message_start_time:
            cb.message_start_time = log_time
        if log_time > cb.message_end_time:
            cb.message_end_time = log_time
        counts, indices, pack = st.channel_message_counts, cb.message_indices, _MESSAGE.pack
        held = self._held
        at = self._held_end if held else buf.tell()
        for channel_id, data in messages:
            counts[channel_id] += 1
            n = len(data)
            index = indices.get(channel_id)
            if index is None:
                index = indices[channel_id] = Index(channel_id, [])
            index.records.append((log_time, at))
            held += (pack(0x05, 22 + n, channel_id, 0, log_time, log_time), data)
            at += 31 + n
        self._held_end = at
        st.message_count += len(messages)
        cb.num_messages += len(messages)
        if at > limit:
            self._spill()
            self._Writer__maybe_finalize_chunk()  # type: ignore[attr-defined]
