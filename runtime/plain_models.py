"""Scenario sections without pydantic: the base of the generated plain models, and the
one validator that reads raw TOML data into them.

The scenario models of :mod:`runtime.field.scenario` (pydantic) are the one definition
of every key. :mod:`runtime.field.scenario_plain` is *generated* from them
(``python -m runtime.field.generate``): one plain class per model, with the same fields,
defaults and methods, and each field's type and constraints as data (:data:`FIELDS`
of each class). :func:`plain_validate` accepts only what the pydantic model accepts
and gives the same values; anything it is not sure of (a wrong type, a missing key,
an unknown key, a value out of range, a failed model check, a coercion pydantic would
make, such as ``"true"`` for a boolean) makes it give up (None), and the caller
validates with the pydantic model, which then reports the problems in its own words.
So a good scenario never imports pydantic (about 5x ``python -c pass``, issue 17),
and a bad one gets the same errors as before. ``tests/runtime/test_plain_scenario.py``
compares the two on every shipped scenario and on generated inputs.

A field's type is a tuple: ``("float", dimension | None, constraints)``,
``("int", constraints)``, ``("bool",)``, ``("str", constraints)``, ``("literal",
values)``, ``("seq", item, constraints)`` (``tuple[X, ...]``), ``("fixed", items)``
(``tuple[X, Y]``), ``("optional", type)``, ``("model", class)``, ``("dict", key,
value)``, ``("any",)``; constraints are ``(("gt", 0), ("max_length", 16), ...)``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

from runtime.quantities import check_quantity, parse_quantity

#: a field without a default
REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "REQUIRED"})()


class Invalid(Exception):
    """Raised inside :func:`plain_validate` when it gives up (internal)."""


class PlainModel:
    """A frozen scenario section: compared and hashed by its fields, dumped like a
    pydantic model. A generated subclass lists ``__slots__`` and :data:`FIELDS`
    (``(attribute, key, type, default)``, the key being the pydantic alias), and names
    its checks: ``FIELD_CHECKS`` (``(field, method)``: a pydantic field validator,
    called as ``method(value)``) and ``MODEL_CHECKS`` (methods called on the
    finished object), both copied from the model."""

    __slots__ = ()
    FIELDS: ClassVar[tuple[tuple[str, str, Any, Any], ...]] = ()
    FIELD_CHECKS: ClassVar[tuple[tuple[str, str], ...]] = ()
    MODEL_CHECKS: ClassVar[tuple[str, ...]] = ()
    #: ``module:name`` of the pydantic model this class is generated from
    PYDANTIC: ClassVar[str] = ""

    def __init__(self, **values: Any) -> None:
        """Set every field from ``values`` or its default (unvalidated, as pydantic's
        ``model_construct``; see :func:`plain_validate`)."""
        for name, _key, _type, default in self.FIELDS:
            if name in values:
                value = values.pop(name)
            elif default is REQUIRED:
                raise TypeError(f"{type(self).__name__} needs {name!r}")
            else:
                value = dict(default) if type(default) is dict else default
            object.__setattr__(self, name, value)
        if values:
            raise TypeError(f"{type(self).__name__} has no field {next(iter(values))!r}")

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is frozen")

    def _values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, f[0]) for f in self.FIELDS)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._values() == other._values()

    def __hash__(self) -> int:
        return hash((type(self).__name__, tuple(map(_hashable, self._values()))))

    def __repr__(self) -> str:
        inner = ", ".join(f"{f[0]}={getattr(self, f[0])!r}" for f in self.FIELDS)
        return f"{type(self).__name__}({inner})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self._values()))

    def model_dump(
        self, *, mode: str = "python", by_alias: bool = False, exclude: Any = None
    ) -> dict[str, Any]:
        """The fields as plain data, as pydantic's ``model_dump`` gives them (``mode``
        ``"json"``: tuples as lists)."""
        skip = set(exclude or ())
        return {
            (key if by_alias else name): _dump(getattr(self, name), mode, by_alias)
            for name, key, _type, _default in self.FIELDS
            if name not in skip
        }

    @classmethod
    def plain_validate(cls, data: Any) -> Any:
        """``data`` (raw TOML) as this class, or None when only pydantic can say."""
        try:
            return _model(cls, data)
        except Invalid:
            return None


def plain_validate(cls: type[PlainModel], data: Any) -> Any:
    """``data`` validated as the plain model ``cls``, or None (see the module)."""
    return cls.plain_validate(data)


def _rebuild(cls: type[PlainModel], values: tuple[Any, ...]) -> PlainModel:
    new = object.__new__(cls)
    for f, v in zip(cls.FIELDS, values, strict=True):
        object.__setattr__(new, f[0], v)
    return new


def _hashable(value: Any) -> Any:
    if isinstance(value, dict):
        return tuple(sorted(value.items()))
    if isinstance(value, list):
        return tuple(value)
    return value


def _dump(value: Any, mode: str, by_alias: bool) -> Any:
    if isinstance(value, PlainModel):
        return value.model_dump(mode=mode, by_alias=by_alias)
    if isinstance(value, tuple | list):
        items = [_dump(v, mode, by_alias) for v in value]
        return items if mode == "json" or isinstance(value, list) else tuple(items)
    if isinstance(value, dict):
        return {k: _dump(v, mode, by_alias) for k, v in value.items()}
    return value


def _model(cls: type[PlainModel], data: Any) -> PlainModel:
    if type(data) is not dict:
        raise Invalid
    known = {key for _name, key, _type, _default in cls.FIELDS}
    if any(k not in known for k in data):
        raise Invalid  # an unknown key (or a field's own name behind an alias)
    new = object.__new__(cls)
    checks = dict(cls.FIELD_CHECKS)
    for name, key, kind, default in cls.FIELDS:
        if key in data:
            value = _value(kind, data[key])
            if name in checks:
                try:
                    value = getattr(cls, checks[name])(value)
                except ValueError:
                    raise Invalid from None
        elif default is REQUIRED:
            raise Invalid
        else:  # a default is not validated, as in pydantic
            value = dict(default) if type(default) is dict else default
        object.__setattr__(new, name, value)
    for check in cls.MODEL_CHECKS:
        try:
            getattr(new, check)()
        except ValueError:
            raise Invalid from None
    return new


def _bounded(value: Any, constraints: tuple[tuple[str, Any], ...]) -> None:
    for op, bound in constraints:
        if op == "gt":
            ok = value > bound
        elif op == "ge":
            ok = value >= bound
        elif op == "lt":
            ok = value < bound
        elif op == "le":
            ok = value <= bound
        elif op == "min_length":
            ok = len(value) >= bound
        elif op == "max_length":
            ok = len(value) <= bound
        else:  # a constraint this loader does not know: pydantic decides
            ok = False
        if not ok:
            raise Invalid


def _value(kind: tuple[Any, ...], value: Any) -> Any:
    tag = kind[0]
    if tag == "float":
        if kind[1] is not None:
            try:
                value = parse_quantity(kind[1], value)
            except ValueError:
                raise Invalid from None
        if type(value) is int:
            try:
                value = float(value)
            except OverflowError:
                raise Invalid from None
        elif type(value) is not float:
            raise Invalid
        if not math.isfinite(value):
            raise Invalid
        if kind[1] is not None:
            try:
                check_quantity(kind[1], value)
            except ValueError:
                raise Invalid from None
        _bounded(value, kind[2])
        return value
    if tag == "int":
        if type(value) is not int:
            raise Invalid
        _bounded(value, kind[1])
        return value
    if tag == "bool":
        if type(value) is not bool:
            raise Invalid
        return value
    if tag == "str":
        if type(value) is not str:
            raise Invalid
        _bounded(value, kind[1])
        return value
    if tag == "literal":
        if not any(type(value) is type(v) and value == v for v in kind[1]):
            raise Invalid
        return value
    if tag == "seq":
        if type(value) not in (list, tuple):
            raise Invalid
        _bounded(value, kind[2])
        return tuple(_value(kind[1], v) for v in value)
    if tag == "fixed":
        if type(value) not in (list, tuple) or len(value) != len(kind[1]):
            raise Invalid
        return tuple(_value(k, v) for k, v in zip(kind[1], value, strict=True))
    if tag == "optional":
        return None if value is None else _value(kind[1], value)
    if tag == "model":
        return _model(kind[1], value)
    if tag == "dict":
        if type(value) is not dict:
            raise Invalid
        return {_value(kind[1], k): _value(kind[2], v) for k, v in value.items()}
    if tag == "any":
        return value
    raise Invalid
