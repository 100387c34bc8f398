"""The typer-free path for plain command lines of the commands editors run on every save.

``relbeh validate FILE...`` is run by editors and CI hooks (and a short ``relbeh run
SCENARIO`` costs more in start-up than in simulation), where start-up time is the
whole cost: importing typer, its vendored click and the pydantic adapters typer builds
for each parameter took about a third of a cold ``relbeh validate`` (measured with
``python -X importtime``; see ``bench/compile.py``). A command that offers a
:class:`PlainSpec` is therefore run directly when its command line is *plain*: only
options the spec names, each choice spelled exactly as one of its values and given at
most once, no ``--``, at least one argument. Anything else -- ``--help``, an unknown or
misspelt option, a bad value, no file, shell completion -- goes to typer, which
reports it exactly as before. The plain path therefore never has to reproduce click's
messages: it only accepts what click would have parsed to the same values
(``tests/cli/test_cold_start.py`` checks both parsers against each other).
"""

from __future__ import annotations

import importlib
import os
import re
from collections.abc import Callable, Mapping, Sequence
from enum import Enum
from pathlib import Path

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Any

#: The commands with a typer-free path; each module defines ``PLAIN`` and ``run``.
PLAIN_COMMANDS = ("validate", "fmt", "run")

_DIGITS = re.compile(r"[0-9]{1,18}")
_DECIMAL = re.compile(r"[0-9]{1,18}(\.[0-9]{1,18})?")


def plain_int(text: str) -> int | None:
    """A count as click's ``IntRange(min=0)`` reads it, for plain digits only."""
    return int(text) if _DIGITS.fullmatch(text) else None


def plain_float(text: str) -> float | None:
    """A non-negative number as click's ``FloatRange(min=0)`` reads it (plain decimals)."""
    return float(text) if _DECIMAL.fullmatch(text) else None


def plain_path(text: str) -> Path | None:
    """A path as click's ``Path()`` gives it (not empty, not starting with a dash)."""
    return Path(text) if text and not text.startswith("-") else None


class PlainSpec:
    """The options of a command as its plain path accepts them.

    ``flags`` maps each boolean option (default False) to its parameter name;
    ``choices`` maps each option taking one value to its parameter and the Enum the
    value must be (exactly, case included); ``values`` maps an option taking one value
    to its parameter and the converter of the value (``plain_int`` ...: None when the
    value is not plain); ``lists`` maps a repeatable option to its parameter (a list,
    in command-line order); ``arguments`` names the parameter that receives the one or
    more positional arguments, or exactly one converted by ``single`` when it is set.
    """

    __slots__ = ("arguments", "choices", "flags", "lists", "single", "values")

    def __init__(
        self,
        arguments: str,
        flags: Mapping[str, str] | None = None,
        choices: Mapping[str, tuple[str, type[Enum]]] | None = None,
        values: Mapping[str, tuple[str, Callable[[str], Any]]] | None = None,
        lists: Mapping[str, str] | None = None,
        single: Callable[[str], Any] | None = None,
    ) -> None:
        self.arguments = arguments
        self.flags: Mapping[str, str] = flags or {}
        self.choices: Mapping[str, tuple[str, type[Enum]]] = choices or {}
        self.values: Mapping[str, tuple[str, Callable[[str], Any]]] = values or {}
        self.lists: Mapping[str, str] = lists or {}
        self.single = single


def parse_plain(spec: PlainSpec, args: Sequence[str]) -> dict[str, Any] | None:
    """The keyword arguments of a plain command line, or None when it is not plain.

    None is not an error: it means "let typer parse this", so any doubt returns None.
    """
    kwargs: dict[str, Any] = {}
    arguments: list[str] = []
    given: set[str] = set()
    i = 0
    while i < len(args):
        arg = args[i]
        if not arg.startswith("-"):
            arguments.append(arg)
        else:
            name, eq, value = arg.partition("=")
            if name in spec.flags and not eq:
                kwargs[spec.flags[name]] = True
            elif (name in spec.choices or name in spec.values) and name not in given:
                if not eq:
                    if i + 1 == len(args):
                        return None
                    i += 1
                    value = args[i]
                if name in spec.choices:
                    param, enum = spec.choices[name]
                    chosen = next((m for m in enum if m.value == value), None)
                else:
                    param, convert = spec.values[name]
                    chosen = convert(value)
                if chosen is None:
                    return None
                kwargs[param] = chosen
                given.add(name)
            elif name in spec.lists:
                if not eq:
                    if i + 1 == len(args):
                        return None
                    i += 1
                    value = args[i]
                if value.startswith("-"):
                    return None
                kwargs.setdefault(spec.lists[name], []).append(value)
            else:  # '-', '--', '--help', an unknown, misspelt or repeated option
                return None
        i += 1
    if not arguments or (spec.single is not None and len(arguments) != 1):
        return None
    if spec.single is not None:
        chosen = spec.single(arguments[0])
        if chosen is None:
            return None
        kwargs[spec.arguments] = chosen
    else:
        kwargs[spec.arguments] = arguments
    return kwargs


def plain_command(args: Sequence[str]) -> Callable[[], int] | None:
    """The command ``args`` asks for, ready to run without typer, or None.

    Only the named command's module is imported. Shell completion (click reads it from
    ``_RELBEH_COMPLETE``) and Windows (where click expands wildcards itself) always go
    through typer.
    """
    if not args or args[0] not in PLAIN_COMMANDS:
        return None
    if os.name == "nt" or "_RELBEH_COMPLETE" in os.environ:
        return None
    module = importlib.import_module(f"relbeh_cli.cmd_{args[0]}")
    kwargs = parse_plain(module.PLAIN, args[1:])
    if kwargs is None:
        return None
    run: Callable[..., int] = module.run
    return lambda: run(**kwargs)
