"""The channels of a relbeh MCAP log and their JSON schemas (all messages JSON-encoded).

Per robot ``<id>`` (the channel's metadata names the robot and the kind, so no reader
parses topic names)::

    /ticks                   relbeh.Tick           one message per decision tick
    /robots/<id>/state       relbeh.RobotState     commitment, instance, role, state,
                                                   primitive, status, events, ended, up
                                                   (when any changed, or on events)
    /radio                   relbeh.Radio          per robot: messages sent, lost,
                                                   delivered this tick and in all (on
                                                   ticks with traffic)
    /robots/<id>/blackboard  relbeh.Blackboard     every blackboard entry after the tick,
                                                   with the time it was written
    /field/scene             foxglove.SceneUpdate  the field, robots and ball (Foxglove's
                                                   3D panel draws it)

The file's ``relbeh`` metadata record names the log format and its version, the
trace header's ``meta`` and the robots in order. A reader refuses another major
version. The relbeh schemas carry their version in ``$id``; ``foxglove.SceneUpdate`` is
written as the subset of Foxglove's schema that relbeh uses, under Foxglove's name, so
Foxglove recognises it.
"""

from __future__ import annotations

import json
from typing import Any

#: the MCAP profile and the version of this log layout (major.minor: a reader accepts
#: any minor version of its major)
PROFILE = "relbeh"
LOG_FORMAT = "relbeh-mcap"
#: 1.1: the field's moving parts are placed by ``/tf`` (one FrameTransforms per tick)
#: and the scene is updated only when an entity changes; 1.2: a blackboard message
#: carries ``entries`` (key: [value, stamp]) in place of ``values`` (key: value)
LOG_VERSION = "1.2"

TICKS, STATE, RADIO, BLACKBOARD, SCENE = "ticks", "state", "radio", "blackboard", "scene"
TF = "tf"


#: the channels written once for the whole team (the others: once per robot)
TEAM_KINDS = (TICKS, RADIO, SCENE, TF)
_TEAM_TOPICS = {TICKS: "/ticks", RADIO: "/radio", SCENE: "/field/scene", TF: "/tf"}


def topic(kind: str, robot: str | None = None) -> str:
    """The topic of a channel: ``/ticks``, ``/radio``, ``/field/scene``, ``/tf`` or
    ``/robots/<id>/<kind>``."""
    return _TEAM_TOPICS.get(kind) or f"/robots/{robot}/{kind}"


_NULLABLE_STR = {"type": ["string", "null"]}
_COUNT = {"type": "integer", "minimum": 0}
_TIME = {"type": "number", "description": "simulated seconds"}


def _schema(name: str, version: int, description: str, props: dict[str, Any]) -> dict:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"relbeh/{name}/{version}",
        "title": name,
        "description": description,
        "type": "object",
        "properties": props,
        "required": sorted(props),
    }


ROBOT_STATE = _schema(
    "relbeh.RobotState",
    1,
    "One robot after one decision tick: its commitment, role, commitment state and "
    "primitive, and the relational layer's events (see runtime/trace.py). Written when "
    "any of these changed or the tick has events; it holds until the next one.",
    {
        "t": _TIME,
        "commitment": _NULLABLE_STR,
        "instance": _NULLABLE_STR,
        "role": _NULLABLE_STR,
        "state": _NULLABLE_STR,
        "primitive": _NULLABLE_STR,
        "status": {"type": "string"},
        "events": {"type": "array", "items": {"type": "string"}},
        "ended": {"type": "array", "items": {"type": "object"}},
        "up": {"type": "boolean"},
    },
)

TICK = _schema(
    "relbeh.Tick",
    2,
    "One decision tick (the clock that the sparse robot channels refer to). Version 2: "
    "``robots``, the robots that ran the tick in trace order, when not all of them did "
    "(a deployed team's merged trace: a robot that stopped or was killed has no rows).",
    {"t": _TIME, "tick": _COUNT, "robots": {"type": "array", "items": {"type": "string"}}},
)

RADIO_SCHEMA = _schema(
    "relbeh.Radio",
    1,
    "What the team radio did in one tick, per robot in trace order: messages sent, lost "
    "and delivered in the tick and in all so far. Written on ticks with traffic only.",
    {
        "t": _TIME,
        "robots": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "id": {"type": "string"},
                    "sent": _COUNT,
                    "lost": _COUNT,
                    "delivered": _COUNT,
                    "total_sent": _COUNT,
                    "total_lost": _COUNT,
                    "total_delivered": _COUNT,
                },
                "required": [
                    "id",
                    "sent",
                    "lost",
                    "delivered",
                    "total_sent",
                    "total_lost",
                    "total_delivered",
                ],
            },
        },
    },
)

BLACKBOARD_SCHEMA = _schema(
    "relbeh.Blackboard",
    2,
    "Every entry of one robot's blackboard after one tick, as key: [value, stamp] (the "
    "simulated time it was written; a non-finite number is null).",
    {
        "t": _TIME,
        "entries": {
            "type": "object",
            "additionalProperties": {
                "type": "array",
                "prefixItems": [{}, {"type": ["number", "null"]}],
                "minItems": 2,
                "maxItems": 2,
            },
        },
    },
)


def _obj(props: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": props, "required": sorted(props)}


_NUM = {"type": "number"}
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM})
_POSE = _obj({"position": _VEC3, "orientation": _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})})
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_STAMP = _obj({"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}})


def _list(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": item}


SCENE_UPDATE = {
    "title": "foxglove.SceneUpdate",
    "description": "An update to the entities of a 3D scene (the subset relbeh writes).",
    "$comment": "relbeh scene schema version 1; field names follow Foxglove's SceneUpdate",
    "type": "object",
    "properties": {
        "deletions": _list(
            _obj({"timestamp": _STAMP, "type": {"type": "integer"}, "id": {"type": "string"}})
        ),
        "entities": _list(
            {
                "type": "object",
                "properties": {
                    "timestamp": _STAMP,
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": _STAMP,
                    "frame_locked": {"type": "boolean"},
                    "metadata": _list(
                        _obj({"key": {"type": "string"}, "value": {"type": "string"}})
                    ),
                    "cubes": _list(_obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})),
                    "spheres": _list(_obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})),
                    "cylinders": _list(
                        _obj(
                            {
                                "pose": _POSE,
                                "size": _VEC3,
                                "bottom_scale": _NUM,
                                "top_scale": _NUM,
                                "color": _COLOR,
                            }
                        )
                    ),
                    "arrows": _list(
                        _obj(
                            {
                                "pose": _POSE,
                                "shaft_length": _NUM,
                                "shaft_diameter": _NUM,
                                "head_length": _NUM,
                                "head_diameter": _NUM,
                                "color": _COLOR,
                            }
                        )
                    ),
                    "lines": _list(
                        _obj(
                            {
                                "type": {"type": "integer"},
                                "pose": _POSE,
                                "thickness": _NUM,
                                "scale_invariant": {"type": "boolean"},
                                "points": _list(_VEC3),
                                "color": _COLOR,
                                "colors": _list(_COLOR),
                                "indices": _list({"type": "integer"}),
                            }
                        )
                    ),
                    "texts": _list(
                        _obj(
                            {
                                "pose": _POSE,
                                "billboard": {"type": "boolean"},
                                "font_size": _NUM,
                                "scale_invariant": {"type": "boolean"},
                                "color": _COLOR,
                                "text": {"type": "string"},
                            }
                        )
                    ),
                },
                "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked"],
            }
        ),
    },
    "required": ["deletions", "entities"],
}

FRAME_TRANSFORMS = {
    "title": "foxglove.FrameTransforms",
    "description": "Where each robot and the ball are: one transform per moving frame, "
    "from the field's frame (the subset relbeh writes).",
    "$comment": "relbeh tf schema version 1; field names follow Foxglove's FrameTransforms",
    "type": "object",
    "properties": {
        "transforms": _list(
            {
                "type": "object",
                "properties": {
                    "timestamp": _STAMP,
                    "parent_frame_id": {"type": "string"},
                    "child_frame_id": {"type": "string"},
                    "translation": _VEC3,
                    "rotation": _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM}),
                },
                "required": [
                    "timestamp",
                    "parent_frame_id",
                    "child_frame_id",
                    "translation",
                    "rotation",
                ],
            }
        )
    },
    "required": ["transforms"],
}

#: kind -> (schema name, schema)
SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {
    TICKS: ("relbeh.Tick", TICK),
    STATE: ("relbeh.RobotState", ROBOT_STATE),
    RADIO: ("relbeh.Radio", RADIO_SCHEMA),
    BLACKBOARD: ("relbeh.Blackboard", BLACKBOARD_SCHEMA),
    SCENE: ("foxglove.SceneUpdate", SCENE_UPDATE),
    TF: ("foxglove.FrameTransforms", FRAME_TRANSFORMS),
}


def schema_bytes(kind: str) -> bytes:
    """The schema of a channel kind as MCAP stores it (``jsonschema`` encoding)."""
    return json.dumps(SCHEMAS[kind][1], separators=(",", ":")).encode("utf-8")
