"""Write a run as an MCAP log while it goes on: :class:`McapLog`.

Each tick gives one message on ``/ticks``, a state message for each robot whose state
changed (or that had events), one ``/radio`` message when anything was on the air and,
for a run on the field, one blackboard message per robot and one scene update; every
message is JSON
(see :mod:`.schemas`). The file is written to a temporary name and renamed into place
by :meth:`McapLog.commit`, so no reader ever sees a torn log.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from operator import itemgetter
from pathlib import Path
from typing import IO, Any

import orjson
from mcap.writer import CompressionType

from relbeh_cli.mcaplog import schemas as S
from relbeh_cli.mcaplog.records import Writer

_DUMPS = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False, allow_nan=False).encode
_COLOURS = (
    (0.12, 0.47, 0.71),
    (0.84, 0.15, 0.16),
    (0.17, 0.63, 0.17),
    (0.58, 0.40, 0.74),
    (1.00, 0.50, 0.05),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.74, 0.74, 0.13),
)


def _ns(t: float) -> int:
    return max(0, round(t * 1e9))


def finite(value: Any, depth: int = 0) -> Any:
    """``value`` as plain JSON data: tuples as lists, non-finite numbers as None, numpy
    scalars and arrays as numbers and lists, anything else as its ``str``."""
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if depth > 16:
        return str(value)
    if isinstance(value, dict):
        return {str(k): finite(v, depth + 1) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v, depth + 1) for v in value]
    tolist = getattr(value, "tolist", None)  # numpy
    if callable(tolist):
        return finite(tolist(), depth + 1)
    return str(value)


_ORJSON_OPTS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS


def _encode(payload: dict[str, Any]) -> bytes:
    """JSON bytes of a message (orjson writes a NaN or an infinity as null)."""
    try:  # the plain call first: the options cost a sixth more and matter only on a
        return orjson.dumps(payload)  # TypeError (numpy, keys that are not strings)
    except TypeError:
        pass
    try:
        return orjson.dumps(payload, option=_ORJSON_OPTS)
    except TypeError:  # a foreign type somewhere, or nesting too deep
        return orjson.dumps(finite(payload), option=_ORJSON_OPTS)


#: a robot's label (id, commitment, role, state, primitive) in a RobotTick, a frame's row
_TICK_LABEL, _FRAME_LABEL = itemgetter(0, 1, 3, 4, 5), itemgetter(0, 4, 5, 6, 7)
#: a robot's id, and what its state message says but events and ends (in a RobotTick)
_ID, _STATE = itemgetter(0), itemgetter(1, 2, 3, 4, 5, 6, 12)


class _Filled:
    """A JSON message as constant ``pieces`` around number holes (one fewer than the
    pieces). :meth:`fill` writes the numbers with one ``orjson`` call and one join: a
    ``%`` format of the same message costs several times as much, most of it in
    ``repr`` of floats."""

    def __init__(self, pieces: Sequence[str]) -> None:
        self._seq: list[bytes] = [b""] * (2 * len(pieces) - 1)
        self._seq[::2] = [p.encode() for p in pieces]

    def fill(self, holes: Sequence[float]) -> bytes:
        """The message with ``holes`` (finite numbers, in order)."""
        seq = self._seq
        if len(seq) > 1:
            seq[1::2] = orjson.dumps(holes)[1:-1].split(b",")
        return b"".join(seq)


def _items(opening: Sequence[str], key: str, items: Sequence[Sequence[str]]) -> list[str]:
    """The pieces of a message that ends in ``"key":[item, ...]}``: ``opening`` its
    pieces before (from ``{``), each item given as its own pieces."""
    pieces = [*opening[:-1], opening[-1] + f'"{key}":[']
    for i, item in enumerate(items):
        pieces[-1] += ("," if i else "") + item[0]
        pieces.extend(item[1:])
    pieces[-1] += "]}"
    return pieces


def _transforms(frames: Sequence[str]) -> _Filled:
    """The ``/tf`` message (a ``foxglove.FrameTransforms``) placing ``frames`` in the
    field's frame; six holes a frame: the stamp's seconds and nanoseconds, x, y and the
    rotation's z and w (a turn about the vertical)."""
    return _Filled(
        _items(
            ["{"],
            "transforms",
            [
                (
                    '{"timestamp":{"sec":',
                    ',"nsec":',
                    '},"parent_frame_id":"field","child_frame_id":'
                    + _DUMPS(child)
                    + ',"translation":{"x":',
                    ',"y":',
                    ',"z":0.0},"rotation":{"x":0.0,"y":0.0,"z":',
                    ',"w":',
                    "}}",
                )
                for child in frames
            ],
        )
    )


def _radio(robots: Sequence[str]) -> _Filled:
    """The ``/radio`` message of ``robots``: the time, then six counts a robot (sent,
    lost and delivered this tick, and in all)."""
    names = ("sent", "lost", "delivered", "total_sent", "total_lost", "total_delivered")
    robot = [f',"{n}":' for n in names]
    return _Filled(
        _items(
            ['{"t":', ","],
            "robots",
            [('{"id":' + orjson.dumps(rid).decode() + robot[0], *robot[1:], "}") for rid in robots],
        )
    )


class McapLog:
    """An MCAP log of one run for the robots ``robots`` (in their trace order).

    ``meta`` is the trace header's meta (scenario, seed, overrides). ``field`` -- the
    drawing meta of :func:`relbeh_cli.render.html.field_meta` -- adds the blackboard
    channels and the scene; without it (a trace converted from JSON Lines) the log has
    state and radio channels only.
    """

    def __init__(
        self,
        stream: IO[bytes],
        meta: dict[str, Any],
        robots: Sequence[str],
        field: dict[str, Any] | None = None,
    ) -> None:
        self._stream = stream
        self._file: Any = None  # the AtomicFile of open()
        self.robots = tuple(robots)
        self.field = field
        self.messages = 0
        # LZ4: a fifth of ZSTD's CPU for a log about 1.7 times the size (both are read by
        # Foxglove and by the mcap library). No CRCs: the chunks' CRC32 over every
        # uncompressed byte cost ~2 % of a logged run (4.9 M instructions of eight.toml's
        # 263 M); MCAP's CRC 0 means "none", which every reader accepts
        w = Writer(stream, compression=CompressionType.LZ4, enable_crcs=False)
        w.start(profile=S.PROFILE, library=f"relbeh {_version()}")
        self._w = w
        kinds = (S.TICKS, S.STATE, S.RADIO) + (
            (S.BLACKBOARD, S.SCENE, S.TF) if field is not None else ()
        )
        schema_ids = {
            k: w.register_schema(S.SCHEMAS[k][0], "jsonschema", S.schema_bytes(k)) for k in kinds
        }
        self._channels: dict[tuple[str, str | None], int] = {}
        for k in kinds:
            if k in S.TEAM_KINDS:
                self._channels[(k, None)] = w.register_channel(
                    S.topic(k), "json", schema_ids[k], {"kind": k}
                )
        for rid in self.robots:
            for k in kinds:
                if k not in S.TEAM_KINDS:
                    self._channels[(k, rid)] = w.register_channel(
                        S.topic(k, rid), "json", schema_ids[k], {"robot": rid, "kind": k}
                    )
        w.add_metadata(
            "relbeh",
            {
                "format": S.LOG_FORMAT,
                "version": S.LOG_VERSION,
                "meta": _DUMPS(finite(meta)),
                "robots": _DUMPS(list(self.robots)),
            },
        )
        self._radio = _radio(self.robots)
        self._ticks_channel = self._channels[(S.TICKS, None)]
        self._radio_channel = self._channels[(S.RADIO, None)]
        self._bb_channels = [
            (rid, self._channels[(S.BLACKBOARD, rid)]) for rid in self.robots if field is not None
        ]
        self._bb_sim: Any = None  # the simulation whose blackboards _bb_of holds
        self._bb_of: list[tuple[int, dict[str, Any]]] = []  # (channel, message)
        self._totals = {rid: [0, 0, 0] for rid in self.robots}
        self._last_state: dict[str, tuple] = {}
        self.ticks = 0
        self._scene_started = False
        self._labels: dict[tuple, tuple[str, str]] = {}
        self._shown: dict[str, tuple] = {}  # robot -> the label key its entity shows
        self._last_labels: tuple | None = None  # every robot's label in the last scene
        if field is not None:
            rr = field["robot_radius"]
            self._robot_template = [
                _robot_template(_COLOURS[i % len(_COLOURS)], rr, rid)
                for i, rid in enumerate(self.robots)
            ]
            self._ball_template = _ball_template(2 * field["ball_radius"])
            self._tf_frames = (*(f"robot/{rid}" for rid in self.robots), "ball")
            self._tf_all = _transforms(self._tf_frames)  # every frame: the usual message
            self._scene_channel = self._channels[(S.SCENE, None)]
            self._tf_channel = self._channels[(S.TF, None)]

    @classmethod
    def open(
        cls,
        path: str | Path,
        meta: dict[str, Any],
        robots: Sequence[str],
        field: dict[str, Any] | None = None,
    ) -> McapLog:
        """A log written atomically to ``path`` (put in place by :meth:`commit`)."""
        from relbeh_cli.common import AtomicFile

        out = AtomicFile(path, binary=True)
        try:
            log = cls(out.stream, meta, robots, field)
        except BaseException:
            out.abort()
            raise
        log._file = out
        return log

    # ------------------------------------------------------------------ messages

    def _add(self, kind: str, robot: str | None, t: float, payload: dict[str, Any]) -> None:
        ns = _ns(t)
        self._w.add_message(self._channels[(kind, robot)], ns, _encode(payload), ns)
        self.messages += 1

    def write(self, record: Any) -> None:
        """One tick record: a :class:`runtime.trace.TickRecord` or its JSON form.

        The tick goes on ``/ticks``; a robot's state only when it differs from the last
        one written or the tick has events or ends (readers carry the state forward);
        the team's radio only when a robot sent, lost or got something (readers take
        zeros)."""
        if isinstance(record, dict):
            t, robots = record["t"], [_robot_row(r) for r in record["robots"]]
        else:
            t, robots = record.t, record.robots
        out: list[tuple[int, bytes]] = []
        self._tick(t, robots, out)
        self._w.add_messages(_ns(t), out)
        self.messages += len(out)

    __call__ = write

    def _tick(
        self, t: float, robots: Sequence[Sequence[Any]], out: list[tuple[int, bytes]]
    ) -> None:
        """:meth:`write`'s messages, appended to ``out`` as ``(channel, data)``."""
        channels = self._channels
        tick: dict[str, Any] = {"t": t, "tick": self.ticks}
        ids = tuple(map(_ID, robots))
        if ids != self.robots:
            tick["robots"] = list(ids)  # not every robot ran this tick
        out.append((self._ticks_channel, _encode(tick)))
        self.ticks += 1
        last = self._last_state
        traffic = False
        for rid, r in zip(ids, robots, strict=True):
            events, ended, key = r[7], r[11], _STATE(r)
            if events or ended or last.get(rid) != key:
                last[rid] = key
                state = {
                    "t": t,
                    "commitment": r[1],
                    "instance": r[2],
                    "role": r[3],
                    "state": r[4],
                    "primitive": r[5],
                    "status": r[6],
                    "events": list(events),
                    "ended": [e if isinstance(e, dict) else e._asdict() for e in ended],
                    "up": r[12],
                }
                out.append((channels[(S.STATE, rid)], _encode(state)))
            if r[8] or r[9] or r[10]:
                traffic = True
        if traffic and ids == self.robots:  # every robot: the message's numbers in one call
            holes: list[float] = [t]
            for r in robots:
                tot = self._totals[r[0]]
                tot[0] += r[8]
                tot[1] += r[9]
                tot[2] += r[10]
                holes += (r[8], r[9], r[10], *tot)
            out.append((self._radio_channel, self._radio.fill(holes)))
        elif traffic:
            radio = []
            totals = self._totals
            for r in robots:
                tot = totals[r[0]]
                tot[0] += r[8]
                tot[1] += r[9]
                tot[2] += r[10]
                radio.append(
                    {
                        "id": r[0],
                        "sent": r[8],
                        "lost": r[9],
                        "delivered": r[10],
                        "total_sent": tot[0],
                        "total_lost": tot[1],
                        "total_delivered": tot[2],
                    }
                )
            out.append((self._radio_channel, _encode({"t": t, "robots": radio})))

    def write_blackboard(
        self, robot: str, t: float, entries: Mapping[str, tuple[Any, float]]
    ) -> None:
        """``robot``'s blackboard after tick ``t``: its ``entries`` (``key -> (value,
        stamp)``, as :meth:`runtime.blackboard.Blackboard.entries` gives them)."""
        self._add(S.BLACKBOARD, robot, t, {"t": t, "entries": entries})

    def write_scene(self, frame: dict[str, Any]) -> None:
        """The field at one replay frame (see :func:`runtime.field.run.frame_of`).

        ``/tf`` gets one ``FrameTransforms`` per frame: where each robot's frame
        (``robot/<id>``) and the ball's (``ball``) are in the field's. ``/field/scene``
        gets a ``SceneUpdate`` only when an entity changes: the field, every robot (a
        cylinder with a heading arrow and a label, locked to its frame) and the ball in
        the first; afterwards a robot whose label (commitment, role, state, primitive)
        changed. Foxglove keeps an entity until it is replaced, and moves it with its
        frame, so the log shows what a full scene per tick would, at a fraction of its
        size and cost. The JSON is filled into templates made once per log."""
        t = frame["t"]
        robots = frame["robots"]
        out: list[tuple[int, bytes]] = []
        poses = [(float(r[1]), float(r[2]), float(r[3])) for r in robots]
        ball = (float(frame["ball"][0]), float(frame["ball"][1]))
        self._scene(t, tuple(map(_FRAME_LABEL, robots)), poses, ball, out)
        self._w.add_messages(_ns(t), out)
        self.messages += len(out)

    def _scene(
        self,
        t: float,
        labels: tuple[tuple[Any, ...], ...],
        poses: Sequence[Sequence[float]],
        ball: Sequence[float],
        out: list[tuple[int, bytes]],
    ) -> None:
        """:meth:`write_scene`'s messages for the robots (in the log's order) at ``t``,
        appended to ``out``: each robot's label ``(id, commitment, role, state,
        primitive)`` from ``labels``, its pose ``(x, y, heading, ...)`` from ``poses``,
        and the ball's ``[x, y]``."""
        sec, nsec = int(t), min(999_999_999, round((t - int(t)) * 1e9))
        if labels != self._last_labels:  # the first scene, or a robot's label changed
            self._last_labels = labels
            self._entities(f'{{"sec":{sec},"nsec":{nsec}}}', labels, out)
        sin, cos = math.sin, math.cos
        try:
            holes = [
                v for p in poses for v in (sec, nsec, p[0], p[1], sin(p[2] / 2), cos(p[2] / 2))
            ]
            holes += (sec, nsec, ball[0], ball[1], 0.0, 1.0)
            whole = math.isfinite(sum(holes)) and len(poses) == len(self._tf_frames) - 1
        except ValueError:  # sin of an infinite heading
            whole = False
        if whole:
            out.append((self._tf_channel, self._tf_all.fill(holes)))
            return
        # a robot or the ball thrown out of the world: its frame is left out (never a
        # NaN in the log); x + y + h is finite only if all three are
        frames, holes = [], []
        for frame, p in zip(self._tf_frames, poses, strict=False):
            if math.isfinite(p[0] + p[1] + p[2]):
                frames.append(frame)
                holes += (sec, nsec, p[0], p[1], sin(p[2] / 2), cos(p[2] / 2))
        if math.isfinite(ball[0] + ball[1]):
            frames.append("ball")
            holes += (sec, nsec, ball[0], ball[1], 0.0, 1.0)
        out.append((self._tf_channel, _transforms(frames).fill(holes)))

    def _entities(
        self, stamp: str, labels: Sequence[tuple[Any, ...]], out: list[tuple[int, bytes]]
    ) -> None:
        """The ``SceneUpdate`` of the entities that changed: the field and the ball in the
        first, and each robot whose label is not the one its entity shows."""
        first = not self._scene_started
        self._scene_started = True
        field = self.field
        parts = [_DUMPS(_field_entity(field, stamp))] if first and field is not None else []
        tpl, names_of, shown = self._robot_template, self._labels, self._shown
        for i, key in enumerate(labels):
            if shown.get(key[0]) != key:
                shown[key[0]] = key
                names = names_of.get(key)
                if names is None:
                    if len(names_of) > 4096:
                        names_of.clear()
                    names = names_of[key] = _robot_names(*key)
                parts.append(tpl[i] % (stamp, names[0], names[1]))
        if first:
            parts.append(self._ball_template % stamp)
        if parts:
            data = '{"deletions":[],"entities":[' + ",".join(parts) + "]}"
            out.append((self._scene_channel, data.encode()))

    def observe(self, record: Any, sim: Any, world: Any) -> None:
        """The ``observer`` of :func:`runtime.field.run.run_scenario`: the tick's record,
        every robot's blackboard and (on the field) the scene, in one write."""
        t, robots = record.t, record.robots
        out: list[tuple[int, bytes]] = []
        self._tick(t, robots, out)
        if self.field is not None:
            # the blackboards: what write_blackboard writes, each robot's entries (its
            # own mapping, the same for the blackboard's life: a copy of the values
            # alone cost more than encoding them) in a message made once per run
            if self._bb_sim is not sim:
                self._bb_sim = sim
                self._bb_of = [
                    (c, {"t": t, "entries": sim.blackboard(rid).entries()})
                    for rid, c in self._bb_channels
                ]
            dumps = orjson.dumps
            for channel, message in self._bb_of:
                message["t"] = t
                try:
                    out.append((channel, dumps(message)))
                except TypeError:  # numpy, keys that are not strings, foreign types
                    out.append((channel, _encode(message)))
            # the scene straight from the physics, as the world reads it for the next
            # tick's sensing (what frame_of gives, without its rounding)
            truth, ball = world.truth()
            labels = tuple(map(_TICK_LABEL, robots))
            self._scene(t, labels, [truth[r.id] for r in robots], ball, out)
        self._w.add_messages(_ns(t), out)
        self.messages += len(out)

    # ------------------------------------------------------------------ closing

    def commit(self) -> None:
        """Finish the log (its summary and index) and, for :meth:`open`, put it in place."""
        self._w.finish()
        if self._file is None:
            self._stream.flush()
            return
        out, self._file = self._file, None
        out.commit()

    def abort(self) -> None:
        """Drop a log being written (nothing replaces the target)."""
        if self._file is not None:
            out, self._file = self._file, None
            out.abort()


def _robot_row(r: dict[str, Any]) -> tuple:
    """A robot of a tick record's JSON form as the fields of a RobotTick, in order."""
    return (
        r["id"],
        r["commitment"],
        r["instance"],
        r["role"],
        r["state"],
        r["primitive"],
        r["status"],
        r["events"],
        r["sent"],
        r["lost"],
        r["delivered"],
        r.get("ended", ()),
        r.get("up", True),
    )


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("relbeh")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "source"


def _rgba(c: Sequence[float], a: float = 1.0) -> dict[str, float]:
    return {"r": c[0], "g": c[1], "b": c[2], "a": a}


def _pose(x: float, y: float, z: float, heading: float) -> dict[str, Any]:
    return {
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(heading / 2), "w": math.cos(heading / 2)},
    }


def _entity(eid: str, **parts: list[dict[str, Any]]) -> dict[str, Any]:
    """A scene entity with the stamp ``@STAMP@`` (put in by the caller's template)."""
    return {
        "timestamp": "@STAMP@",
        "frame_id": "field",
        "id": eid,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": parts.pop("metadata", []),
        **parts,
    }


def _template(entity: dict[str, Any], holes: dict[str, str]) -> str:
    """``entity`` as JSON with ``%`` holes: ``"@STAMP@"`` becomes ``%s`` and each
    string value ``"@NAME@"`` the format ``holes[NAME]``; other ``%`` are escaped."""
    text = _DUMPS(entity).replace("%", "%%").replace('"@STAMP@"', "%s")
    for name, fmt in holes.items():
        text = text.replace(f'"@{name}@"', fmt)
    return text


def _robot_template(colour: Sequence[float], rr: float, rid: str) -> str:
    """The JSON of one robot's entity with holes, in order: stamp, id and metadata (one
    hole: ``"id":...,"metadata":[...]``), and the label text. The entity is in the
    robot's own frame (``robot/<id>``, placed by ``/tf``) and locked to it."""
    white = _rgba((1, 1, 1))
    entity = _entity(
        "@NAMES@",
        cylinders=[
            {
                "pose": _pose(0.0, 0.0, 0.15, 0.0),
                "size": {"x": 2 * rr, "y": 2 * rr, "z": 0.3},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": _rgba(colour),
            }
        ],
        arrows=[
            {
                "pose": _pose(0.0, 0.0, 0.32, 0.0),
                "shaft_length": rr,
                "shaft_diameter": 0.04,
                "head_length": 0.1,
                "head_diameter": 0.1,
                "color": white,
            }
        ],
        texts=[
            {
                "pose": _pose(0.0, 0.0, 0.5, 0.0),
                "billboard": True,
                "font_size": 14.0,
                "scale_invariant": True,
                "color": white,
                "text": "@LABEL@",
            }
        ],
    )
    del entity["metadata"]
    entity["frame_id"], entity["frame_locked"] = f"robot/{rid}", True
    text = _template(entity, {"LABEL": "%s"})
    return text.replace('"id":"@NAMES@"', "%s", 1)


def _robot_names(rid: str, commitment: Any, role: Any, state: Any, primitive: Any) -> tuple:
    """The JSON of a robot entity's id and metadata, and of its label."""
    meta = [
        {"key": "commitment", "value": str(commitment)},
        {"key": "role", "value": str(role)},
        {"key": "state", "value": str(state)},
        {"key": "primitive", "value": str(primitive)},
    ]
    head = '"id":' + _DUMPS(f"robot/{rid}") + ',"metadata":' + _DUMPS(meta)
    label = rid if state is None else f"{rid} {state}"
    return head, _DUMPS(label)


def _ball_template(d: float) -> str:
    """The ball's entity (in the ``ball`` frame, placed by ``/tf``); one hole: the stamp."""
    entity = _entity(
        "ball",
        spheres=[
            {
                "pose": _pose(0.0, 0.0, d / 2, 0.0),
                "size": {"x": d, "y": d, "z": d},
                "color": _rgba((1.0, 0.55, 0.0)),
            }
        ],
    )
    entity["frame_id"], entity["frame_locked"] = "ball", True
    return _template(entity, {})


def _field_entity(field: dict[str, Any], stamp: str) -> dict[str, Any]:
    """The field (its surface, goals and lines) as a scene entity with ``stamp``."""
    entity = _static_field(field)
    entity["timestamp"] = json.loads(stamp)
    return entity


def _static_field(field: dict[str, Any]) -> dict[str, Any]:
    f = field["field"]
    L, W, M = f["length"], f["width"], f["margin"]
    gw, gd = f["goal_width"], f["goal_depth"]
    white = _rgba((1, 1, 1))
    outline = [(-L / 2, -W / 2), (L / 2, -W / 2), (L / 2, W / 2), (-L / 2, W / 2)]
    return _entity(
        "field",
        cubes=[
            {
                "pose": _pose(0.0, 0.0, -0.01, 0.0),
                "size": {"x": L + 2 * M, "y": W + 2 * M, "z": 0.02},
                "color": _rgba((0.23, 0.49, 0.23)),
            },
            *(
                {
                    "pose": _pose(s * (L / 2 + gd / 2), 0.0, 0.01, 0.0),
                    "size": {"x": gd, "y": gw, "z": 0.02},
                    "color": _rgba((1, 1, 1), 0.35),
                }
                for s in (-1, 1)
            ),
        ],
        lines=[
            {
                "type": 1,  # LINE_LOOP
                "pose": _pose(0.0, 0.0, 0.0, 0.0),
                "thickness": 0.04,
                "scale_invariant": False,
                "points": [{"x": x, "y": y, "z": 0.0} for x, y in outline],
                "color": white,
                "colors": [],
                "indices": [],
            },
            {
                "type": 0,  # LINE_STRIP
                "pose": _pose(0.0, 0.0, 0.0, 0.0),
                "thickness": 0.04,
                "scale_invariant": False,
                "points": [{"x": 0.0, "y": -W / 2, "z": 0.0}, {"x": 0.0, "y": W / 2, "z": 0.0}],
                "color": white,
                "colors": [],
                "indices": [],
            },
        ],
    )
