"""Worlds and primitives by name: the :class:`Registry` a run is given, and plug-ins.

A scenario names its world (``world = "warehouse"``) and a plan may name a primitive
(``plans.lift.primitive = "warehouse.lift"``); TOML never imports code. The names are
resolved in a :class:`Registry` object passed to whoever loads or runs the scenario;
there is no module-level registry. :meth:`Registry.installed` adds what installed
packages declare as entry points (:mod:`importlib.metadata`):

* group ``relbeh.worlds``: the object is a :class:`WorldKind` (or a function returning
  one), e.g. ``warehouse = "relbeh_warehouse:WORLD"``;
* group ``relbeh.primitives``: the object is a factory
  ``f(world, robot, call, blackboard) -> Primitive`` (:class:`runtime.world.Primitive`).

A plug-in that fails to load is not fatal: its name and the error are kept in
:attr:`Registry.problems` and reported when a scenario names it.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from runtime.needs import Provides, missing, needs
from runtime.stack import with_inner

WORLDS_GROUP = "relbeh.worlds"
PRIMITIVES_GROUP = "relbeh.primitives"

PrimitiveFactory = Callable[..., Any]


@dataclass(frozen=True)
class WorldKind:
    """A kind of world a scenario can name.

    * ``load(data, overrides, *, base_dir, file, check_files) -> scenario`` validates a
      parsed TOML table (raising :class:`runtime.scenario.ScenarioError`);
    * ``provides(scenario, registry) -> Provides`` says what the world offers, so a
      behaviour needing more is refused at load time;
    * ``run(scenario, seed, overrides, *, modules, registry, until, trace, record,
      rulebook, progress) -> RunResult`` runs it to its stop rule;
    * ``build(scenario, seed, modules, registry) -> Simulation`` (optional) gives the
      run's parts without running it (for a world run as its own process);
    * ``specs(scenario, modules) -> list[RobotSpec]`` (optional) gives the engine spec
      of each robot as a run of this world makes it (its global keys, its policy), for
      a robot run as its own process; without it, the plain
      :func:`runtime.scenario.robot_specs` of the scenario's robots.
    """

    name: str
    load: Callable[..., Any]
    provides: Callable[[Any, Registry], Provides]
    run: Callable[..., Any]
    build: Callable[..., Any] | None = None
    doc: str = ""
    #: ``lint(scenario, needs) -> problems``: scenario keys the behaviour never uses
    lint: Callable[..., list[tuple[str, str]]] | None = None
    specs: Callable[..., Any] | None = None


class Registry:
    """Worlds and primitives by name, for one program (pass it in; never global).

    A registry of :meth:`installed` plug-ins scans the installed packages' entry points
    when first asked for something the built-in worlds cannot answer (another world,
    the primitives, the list of worlds, the load problems): a run on a built-in world
    never pays for the scan (reading every installed package's metadata, about 5x
    ``python -c pass``, issue 17). A plug-in cannot replace a built-in world, so the
    answer for a built-in one is the same either way."""

    def __init__(
        self,
        worlds: Iterable[WorldKind] = (),
        primitives: Mapping[str, PrimitiveFactory] | None = None,
        problems: Iterable[tuple[str, str]] = (),
    ) -> None:
        self._worlds: dict[str, WorldKind] = {}
        for w in worlds:
            self._worlds[w.name] = w
        self._primitives: dict[str, PrimitiveFactory] = dict(primitives or {})
        self._problems: list[tuple[str, str]] = list(problems)
        #: the entry points still to scan (see :meth:`installed`)
        self._find: Callable[[str], Iterable[Any]] | None = None

    @property
    def worlds(self) -> dict[str, WorldKind]:
        """Every world by name, the installed plug-ins' included."""
        self._scan()
        return self._worlds

    @property
    def primitives(self) -> dict[str, PrimitiveFactory]:
        """Every plug-in primitive by name."""
        self._scan()
        return self._primitives

    @property
    def problems(self) -> list[tuple[str, str]]:
        """(entry point, error) for plug-ins that could not be loaded."""
        self._scan()
        return self._problems

    @classmethod
    def installed(
        cls,
        builtins: Iterable[WorldKind] = (),
        entry_points: Callable[[str], Iterable[Any]] | None = None,
    ) -> Registry:
        """``builtins`` plus every world and primitive installed packages declare
        (scanned when first needed). ``entry_points(group)`` defaults to
        :func:`importlib.metadata.entry_points`."""
        registry = cls(builtins)
        registry._find = entry_points or _installed_entry_points
        return registry

    def _scan(self) -> None:
        """Load the installed plug-ins, once."""
        find, self._find = self._find, None
        if find is None:
            return
        worlds = list(self._worlds.values())
        primitives: dict[str, PrimitiveFactory] = {}
        problems: list[tuple[str, str]] = []
        taken = {w.name for w in worlds}
        for ep in find(WORLDS_GROUP):
            try:
                obj = ep.load()
                kind = obj if isinstance(obj, WorldKind) else obj()
                if not isinstance(kind, WorldKind):
                    raise TypeError(f"{ep.value} is not a runtime.plugins.WorldKind")
                if kind.name in taken:
                    raise ValueError(f"world {kind.name!r} is already registered")
            except Exception as exc:  # a broken plug-in must not break the program
                problems.append((f"{WORLDS_GROUP}:{ep.name}", f"{type(exc).__name__}: {exc}"))
                continue
            taken.add(kind.name)
            worlds.append(kind)
        for ep in find(PRIMITIVES_GROUP):
            try:
                f = ep.load()
                if not callable(f):
                    raise TypeError(f"{ep.value} is not callable")
            except Exception as exc:
                problems.append((f"{PRIMITIVES_GROUP}:{ep.name}", f"{type(exc).__name__}: {exc}"))
                continue
            primitives.setdefault(ep.name, f)
        self._worlds = {w.name: w for w in worlds}
        self._primitives.update(primitives)
        self._problems += problems

    def world(self, name: str) -> WorldKind:
        """The world kind ``name``; a ``KeyError`` whose message names the known ones,
        a close match, and the plug-in's load error if it failed to load."""
        kind = self._worlds.get(name) or self.worlds.get(name)  # built-in, else scan
        if kind is not None:
            return kind
        raise KeyError(self._unknown("world", name, self.worlds, WORLDS_GROUP))

    def primitive(self, name: str) -> PrimitiveFactory:
        f = self.primitives.get(name)
        if f is not None:
            return f
        raise KeyError(self._unknown("primitive", name, self.primitives, PRIMITIVES_GROUP))

    def _unknown(self, kind: str, name: str, known: Mapping[str, Any], group: str) -> str:
        msg = f"no {kind} {name!r} is registered (known: {', '.join(sorted(known)) or 'none'})"
        close = difflib.get_close_matches(name, list(known), n=1)
        if close:
            msg += f"; did you mean {close[0]!r}?"
        broken = [e for ep, e in self.problems if ep == f"{group}:{name}"]
        if broken:
            msg += f"; the installed plug-in failed to load: {broken[0]}"
        else:
            msg += f"; install a package declaring it in the entry-point group {group!r}"
        return msg


def _installed_entry_points(group: str) -> Iterable[Any]:
    from importlib import metadata  # imported with the scan: a fifth of a run's start-up

    return metadata.entry_points(group=group)


def check_world(
    kind: WorldKind, scenario: Any, modules: Any, registry: Registry
) -> list[tuple[str, str]]:
    """``(key, message)`` for everything the behaviour files need that ``kind``'s world
    does not provide (and what its ``lint`` finds): empty means the run may start."""
    robots = getattr(scenario, "robots", ())
    roles = {r.player_role for r in robots}
    need = needs(modules, roles)
    try:
        have = kind.provides(scenario, registry)
    except ValueError as exc:
        return [("plans", str(exc))]
    commitments = [c.name for m in modules for c in with_inner(m.commitments)]
    out = missing(need, have, commitments)
    if kind.lint is not None:
        out += kind.lint(scenario, need)
    return out
