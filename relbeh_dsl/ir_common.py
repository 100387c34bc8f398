"""What the two realisations of the IR share: its constants, its enums, and the base of
the plain classes. Nothing here imports pydantic.

The IR has one definition, :mod:`relbeh_dsl.ir` (frozen pydantic models: the contract
with the runtime, the verifier and the exporters, with its JSON form and schema).
:mod:`relbeh_dsl.ir_plain` is generated from it (``python -m relbeh_dsl.generate``):
the same classes, fields, defaults and methods as plain frozen Python classes. The
compiler lowers into and checks the plain classes, so that a command that only checks
(``relbeh validate``, an editor's save hook) never pays for importing pydantic and
building its models; :func:`relbeh_dsl.compiler.compile_source` converts the result
into the pydantic IR when asked for a module (issue 10 §5).
"""

from __future__ import annotations

from enum import Enum

from relbeh_dsl.frozen import Frozen as Frozen

IR_VERSION = "1.4"

#: The fixed states of every commitment (§4.1.2): setup and end phases.
REQUEST = "request"
ACCEPT = "accept"
DONE = "done"
FAILED = "failed"
SETUP_STATES = (REQUEST, ACCEPT)
END_STATES = (DONE, FAILED)


class Dimension(str, Enum):
    """The physical dimension of a value; comparisons require equal dimensions."""

    NONE = "none"  # a pure number or a count
    TIME = "time"  # seconds
    LENGTH = "length"  # metres
    ANGLE = "angle"  # radians
    SPEED = "speed"  # metres per second


class ValueType(str, Enum):
    """Types of vocabulary parameters, quantities and heuristic results."""

    BOOL = "bool"
    NUMBER = "number"  # with a Dimension
    POINT = "point"  # (x, y) in metres, field coordinates
    POSE = "pose"  # (x, y, heading)
    ROBOT = "robot"  # a team-mate identity
    SYMBOL = "symbol"  # one of the vocabulary's symbols


class Phase(str, Enum):
    SETUP = "setup"
    LOOP = "loop"
    END = "end"


#: The one table of communication parameters: the name a ``params`` block (and an
#: experiment) gives each one -> its ``CommParams`` field. A count (``int``
#: field) has no unit; every other parameter is a time.
COMM_PARAMS: dict[str, str] = {
    "contact.repeat": "contact_repeat",
    "contact.timeout": "contact_timeout",
    "repeat.max": "repeat_max",
    "request.timeout": "request_timeout",
    "setup.minTimeDiff": "setup_min_time_diff",
}


def node_fields(node: object) -> tuple[str, ...]:
    """The field names of an IR node of either realisation, in declaration order
    (plain: ``field_names``; pydantic: ``model_fields``); ``()`` for anything else.
    A walker over the IR that uses this and the class names (the same in both) reads
    the plain IR of ``relbeh run`` and the pydantic IR of a ``.json`` file alike."""
    cls = type(node)
    names = getattr(cls, "field_names", None)
    if names is not None:
        return names
    fields = getattr(cls, "model_fields", None)
    return tuple(fields) if isinstance(fields, dict) else ()


def node_data(value: object) -> object:
    """An IR value of either realisation as JSON data: what the pydantic model's
    ``model_dump(mode="json")`` gives (every field by name, tuples as lists, enums as
    their values), so the plain IR of ``relbeh run`` crosses a process boundary as the
    pydantic IR does."""
    fields = node_fields(value)
    if fields:
        return {f: node_data(getattr(value, f)) for f in fields}
    if isinstance(value, tuple | list):
        return [node_data(v) for v in value]
    if isinstance(value, Enum):
        return value.value
    return value
