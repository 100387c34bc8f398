"""The lean MCAP writer (`mcaplog.records`): the library's bytes, a tick's messages in a chunk."""

from __future__ import annotations

import io

from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from relbeh_cli.mcaplog.records import Writer as LeanWriter

_MESSAGE = st.tuples(st.integers(0, 2), st.binary(max_size=300))


def _log(cls: type[Writer], ticks: list[list[tuple[int, bytes]]], lean: bool) -> bytes:
    """A log of ``ticks`` (each a list of (channel index, data), logged at one time),
    with 512-byte chunks and a channel registered half-way (inside a chunk)."""
    out = io.BytesIO()
    w = cls(out, chunk_size=512, compression=CompressionType.LZ4, enable_crcs=False)
    w.start(profile="relbeh", library="test")
    schema = w.register_schema("s", "jsonschema", b"{}")
    channels = [w.register_channel(f"/c{i}", "json", schema) for i in range(2)]
    for k, tick in enumerate(ticks):
        if k == len(ticks) // 2:
            channels.append(w.register_channel("/late", "json", schema))
        msgs = [(channels[min(c, len(channels) - 1)], data) for c, data in tick]
        if lean:
            assert isinstance(w, LeanWriter)
            w.add_messages(1000 * k, msgs)
        else:
            for channel, data in msgs:
                w.add_message(channel, 1000 * k, data, 1000 * k)
    w.finish()
    return out.getvalue()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(_MESSAGE, max_size=1), max_size=40))
def test_one_message_a_tick_is_the_library_bytes(ticks: list[list[tuple[int, bytes]]]) -> None:
    assert _log(LeanWriter, ticks, lean=True) == _log(Writer, ticks, lean=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(_MESSAGE, max_size=6), max_size=30))
def test_ticks_read_back_in_order(ticks: list[list[tuple[int, bytes]]]) -> None:
    # the library may cut a chunk inside a tick, the lean writer after it: the same
    # messages, times and channels either way
    def read(data: bytes) -> list[tuple[str, int, bytes]]:
        reader = make_reader(io.BytesIO(data))
        return [(c.topic, m.log_time, m.data) for _s, c, m in reader.iter_messages()]

    got = read(_log(LeanWriter, ticks, lean=True))
    assert got == read(_log(Writer, ticks, lean=False))
    assert len(got) == sum(map(len, ticks))
