"""The typer-free path for plain command lines of the commands editors run on every save.

``relbeh validate FILE...`` is run by editors and CI hooks, where start-up time is the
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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

#: The commands with a typer-free path; each module defines ``PLAIN`` and ``run``.
PLAIN_COMMANDS = ("validate", "fmt")


@dataclass(frozen=True)
class PlainSpec:
    """The options of a command as its plain path accepts them.

    ``flags`` maps each boolean option (default False) to its parameter name;
    ``choices`` maps each option taking one value to its parameter and the Enum the
    value must be (exactly, case included); ``arguments`` names the parameter that
    receives the one or more positional arguments.
    """

    arguments: str
    flags: Mapping[str, str] = field(default_factory=dict)
    choices: Mapping[str, tuple[str, type[Enum]]] = field(default_factory=dict)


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
            elif name in spec.choices and name not in given:
                if not eq:
                    if i + 1 == len(args):
                        return None
                    i += 1
                    value = args[i]
                param, enum = spec.choices[name]
                chosen = next((m for m in enum if m.value == value), None)
                if chosen is None:
                    return None
                kwargs[param] = chosen
                given.add(name)
            else:  # '-', '--', '--help', an unknown, misspelt or repeated option
                return None
        i += 1
    if not arguments:
        return None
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
