"""Immutable value objects without dataclasses: the base of the syntax tree, the
diagnostics and the plain IR.

``dataclasses`` imports ``inspect`` (and with it ``ast``, ``dis``, ``tokenize``) and
compiles several methods per class with ``exec``: for the forty-odd classes a
``relbeh validate`` loads, that was about a quarter of its start-up (issue 10 §5).
A :class:`Frozen` subclass spells out its ``__slots__`` and ``__init__`` instead and
inherits value semantics from here: compared and hashed by its fields, immutable,
copied with changes by :meth:`Frozen.model_copy` (the name the pydantic IR uses).
"""

from __future__ import annotations

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any, ClassVar

#: sets a field of a frozen object (in ``__init__`` only)
set_field = object.__setattr__


class Frozen:
    """An immutable value: compared and hashed by its fields, like a frozen dataclass
    or pydantic model. A subclass lists its fields in ``__slots__`` (declaration
    order), sets ``field_names = __slots__`` and sets each field in its ``__init__``
    with :data:`set_field`."""

    __slots__ = ()
    #: the field names, in declaration order (the pydantic model's ``model_fields``)
    field_names: ClassVar[tuple[str, ...]] = ()

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is frozen")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} is frozen")

    def _values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, f) for f in self.field_names)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._values() == other._values()

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._values()))

    def __repr__(self) -> str:
        inner = ", ".join(f"{f}={getattr(self, f)!r}" for f in self.field_names)
        return f"{type(self).__name__}({inner})"

    def model_copy(self, *, update: dict[str, Any] | None = None) -> Any:
        """A copy with the fields of ``update`` replaced (as pydantic's, unvalidated)."""
        new = object.__new__(type(self))
        for f in self.field_names:
            object.__setattr__(new, f, getattr(self, f))
        for f, v in (update or {}).items():
            if f not in self.field_names:
                raise TypeError(f"{type(self).__name__} has no field {f!r}")
            object.__setattr__(new, f, v)
        return new

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self._values()))


def _rebuild(cls: type[Frozen], values: tuple[Any, ...]) -> Frozen:
    """The object of ``cls`` with ``values`` (for pickle and copy)."""
    new = object.__new__(cls)
    for f, v in zip(cls.field_names, values, strict=True):
        object.__setattr__(new, f, v)
    return new
