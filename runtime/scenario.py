"""What every world's scenario file shares: errors, the radio and its faults, overrides.

A scenario file is TOML validated by pydantic models. Each world (the field, the
scripted world, a plug-in's) has its own model for its own keys; the shared models
(``[radio]`` and its faults, the behaviour files) are :mod:`runtime.scenario_models`.
This module holds the rest of what the worlds share, without pydantic, so a radio
fault or a ``--set`` override means the same everywhere: :class:`ScenarioError`
(``key: message`` problems, never a traceback), the engine's radio of a ``[radio]``
section (:func:`radio_config`, :func:`radio_faults`), reading a file
(:func:`read_toml`), validating raw data with overrides (:func:`validate`: by a
generated plain model when the world has one, see :mod:`runtime.plain_models`, else
or for the errors by the pydantic model), and compiling the behaviour files
(:func:`load_modules`, :func:`merged_vocabulary`).
"""

from __future__ import annotations

import importlib
import tomllib
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar, cast

from relbeh_dsl import ir_plain
from runtime.engine import RobotSpec, RuleBook
from runtime.finite import number_problems
from runtime.individual import RoleRule
from runtime.radio import BurstLoss, Crash, Partition, RadioConfig

if TYPE_CHECKING:
    from pydantic import ValidationError

    from relbeh_dsl import ir
    from runtime.scenario_models import BehaviourFiles, RadioSection


class ScenarioError(ValueError):
    """A scenario that cannot be used; ``problems`` are ``(key, message)`` pairs."""

    def __init__(self, problems: Sequence[tuple[str, str]], file: str = "") -> None:
        self.problems = list(problems)
        self.file = file
        super().__init__("; ".join(f"{k}: {m}" if k else m for k, m in self.problems))

    def lines(self) -> list[str]:
        where = f"{self.file}: " if self.file else ""
        return [f"{where}{k}: {m}" if k else f"{where}{m}" for k, m in self.problems]


class KeyedProblems(ValueError):
    """Problems found by a model validator, each with the key it concerns (relative
    to the model validated), so that :func:`_problems` can name the exact key."""

    def __init__(self, problems: Sequence[tuple[str, str]]) -> None:
        self.problems = list(problems)
        super().__init__("; ".join(f"{k}: {m}" if k else m for k, m in self.problems))


def _format_loc(loc: Iterable[Any]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif str(part).startswith(("function-", "tagged-union")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def problems_of(exc: ValidationError) -> list[tuple[str, str]]:
    out = []
    for err in exc.errors():
        key = _format_loc(err["loc"])
        cause = err.get("ctx", {}).get("error")
        if isinstance(cause, KeyedProblems):  # a model validator naming its keys
            for sub, msg in cause.problems:
                out.append((f"{key}.{sub}" if key and sub else key or sub, msg))
            continue
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        out.append((key, msg))
    return out


def parse_override(text: str) -> tuple[list[str], Any]:
    """``a.b.c=VALUE`` -> (["a", "b", "c"], value); VALUE is read as TOML when it can
    be (``0.3``, ``true``, ``[1, 2]``, ``"x"``), else taken as a bare string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError([("--set", f"expected KEY=VALUE, got {text!r}")])
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_override(data: dict[str, Any], path: list[str], value: Any) -> None:
    """Set ``value`` at ``path`` in the raw scenario data; ``robots.<id or index>.key``
    addresses one robot."""
    node: Any = data
    for i, part in enumerate(path):
        last = i == len(path) - 1
        where = ".".join(path[: i + 1])
        if isinstance(node, list):
            idx = next(
                (k for k, r in enumerate(node) if isinstance(r, dict) and r.get("id") == part), None
            )
            if idx is None and part.isdigit() and int(part) < len(node):
                idx = int(part)
            if idx is None:
                if path[:i] == ["robots"]:
                    raise ScenarioError([(where, "no such robot (use its id or index)")])
                span = f"an index from 0 to {len(node) - 1}" if node else "the list is empty"
                raise ScenarioError([(where, f"no such entry ({span})")])
            if last:
                node[idx] = value
            else:
                node = node[idx]
            continue
        if not isinstance(node, dict):
            raise ScenarioError([(where, "cannot set a key inside a value")])
        if last:
            node[part] = value
        else:  # an absent table (None in a validated scenario's dump) is created
            if node.get(part) is None:
                node[part] = {}
            node = node[part]


def deepcopy(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: deepcopy(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [deepcopy(v) for v in x]
    return x


# --------------------------------------------------------------------------- behaviours

Compiler = Callable[[Path], tuple["ir.Module | None", list[Any]]]


def load_modules(
    scenario: BehaviourFiles, compile_rb: Compiler | None = None
) -> tuple[list[ir.Module], list[Any]]:
    """The IR modules of the scenario's behaviour files, and the compile diagnostics.

    ``.json`` files are IR modules (read into the pydantic IR); ``.rb`` files need
    ``compile_rb`` (the compiler; ``relbeh run``'s gives the plain IR). The runtime reads
    either by attribute."""
    modules: list[ir.Module] = []
    diags: list[Any] = []
    for i, p in enumerate(scenario.behaviour_paths()):
        if p.suffix == ".json":
            from pydantic import ValidationError

            from relbeh_dsl import ir

            try:
                module = ir.Module.model_validate_json(p.read_bytes())
            except OSError as exc:
                raise ScenarioError(
                    [(f"behaviours[{i}]", f"cannot read {p}: {exc.strerror or exc}")]
                ) from None
            except ValidationError as exc:
                first = exc.errors()[0]
                where = ".".join(str(x) for x in first["loc"])
                raise ScenarioError(
                    [(f"behaviours[{i}]", f"not an IR module: {p}: {where}: {first['msg']}")]
                ) from None
            problem = ir.name_problem(module)
            if problem is not None:
                raise ScenarioError([(f"behaviours[{i}]", f"not an IR module: {p}: {problem}")])
            bad = number_problems(module)
            if bad:
                raise ScenarioError([(f"behaviours[{i}]", f"{p}: {m}") for m in bad[:5]])
            modules.append(module)
            continue
        if compile_rb is None:
            raise ScenarioError(
                [(f"behaviours[{i}]", f"{p}: .rb files need the compiler (use relbeh run)")]
            )
        compiled, d = compile_rb(p)
        diags.extend(d)
        if compiled is not None:
            modules.append(compiled)
    return modules, diags


def read_toml(path: str | Path, content: bytes | None = None) -> dict[str, Any]:
    """A scenario file's raw TOML table (``content``: its bytes, if already read);
    raises :class:`ScenarioError` naming the file. CRLF and CR-only line ends are read
    as line breaks."""
    path = Path(path)
    try:
        raw = path.read_bytes() if content is None else content
    except OSError as exc:
        raise ScenarioError(
            [("", f"cannot read scenario: {exc.strerror or exc}")], str(path)
        ) from None
    try:
        text = raw.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            [("", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})")],
            str(path),
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([("", f"not valid TOML: {exc}")], str(path)) from None


S = TypeVar("S", bound="BehaviourFiles")


def validate(
    model: type[S],
    data: dict[str, Any],
    overrides: Sequence[str] = (),
    *,
    base_dir: str | Path = "",
    file: str = "",
    check_files: bool = True,
) -> S:
    """Raw scenario data (a parsed TOML table) with ``overrides`` applied, validated as
    ``model``; the input is not changed. Raises :class:`ScenarioError`.

    ``model`` is a pydantic model, or a plain model generated from one
    (:mod:`runtime.plain_models`): that gives its own object when it can vouch for the
    data, and leaves the rest (every bad input among it) to its pydantic model, so the
    problems reported are pydantic's either way."""
    data = deepcopy(data)
    try:
        for text in overrides:
            apply_override(data, *parse_override(text))
    except ScenarioError as exc:
        raise ScenarioError(exc.problems, file) from None
    if "base_dir" in data:
        raise ScenarioError([("base_dir", "unknown key")], file)
    data["base_dir"] = str(base_dir)
    plain = getattr(model, "plain_validate", None)
    sc = None if plain is None else plain(data)
    if sc is None:  # not a plain model, or one that cannot say: pydantic decides
        sc = _pydantic_validate(model, data, file)
    if check_files:
        missing = [
            (f"behaviours[{i}]", f"behaviour file not found: {p}")
            for i, p in enumerate(sc.behaviour_paths())
            if not p.is_file()
        ]
        if missing:
            raise ScenarioError(missing, file)
    return sc


def _pydantic_validate(model: Any, data: dict[str, Any], file: str) -> Any:
    """``data`` validated by ``model``'s pydantic model (a plain model names its own);
    raises :class:`ScenarioError` with pydantic's problems."""
    from pydantic import ValidationError

    source = getattr(model, "PYDANTIC", None)
    if source:
        module, _, name = source.partition(":")
        model = getattr(importlib.import_module(module), name)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(problems_of(exc), file) from None


def with_overrides(scenario: S, overrides: Sequence[str]) -> S:
    """A copy of a validated scenario with ``--set`` overrides, validated the same way."""
    if not overrides:
        return scenario
    data = scenario.model_dump(mode="python", by_alias=True, exclude={"base_dir"})
    return validate(type(scenario), data, overrides, base_dir=scenario.base_dir, check_files=False)


# --------------------------------------------------------------------------- the radio


def radio_config(scenario: Any) -> RadioConfig:
    """The engine's radio for a scenario's ``[radio]`` section, faults included."""
    r: RadioSection = scenario.radio
    b = r.burst
    return RadioConfig(
        latency=r.latency,
        loss=r.loss,
        duplicate=r.duplicate,
        reorder=r.reorder,
        reorder_delay=r.reorder_delay,
        burst=None if b is None else BurstLoss(b.mean_good, b.mean_bad, b.loss),
        partitions=tuple(Partition(p.start, p.until, tuple(p.groups)) for p in r.partition),
        crashes=tuple(
            Crash(c.robot, c.at, c.until, silent=c.kind == "silent", deaf=c.kind == "deaf")
            for c in r.crash
        ),
    )


def radio_faults(scenario: Any) -> list[dict[str, Any]]:
    """The scenario's radio faults, one dict each: ``{"kind": "burst", "mean_good",
    "mean_bad", "loss"}``, ``{"kind": "partition", "from", "until", "groups"}``,
    ``{"kind": "crashed" | "silent" | "deaf", "robot", "at", "until"}``."""
    r: RadioSection = scenario.radio
    out: list[dict[str, Any]] = []
    if r.burst is not None:
        out.append({"kind": "burst", **r.burst.model_dump()})
    for p in r.partition:
        groups = [list(g) for g in p.groups]
        out.append({"kind": "partition", "from": p.start, "until": p.until, "groups": groups})
    for c in r.crash:
        out.append({"kind": c.kind, "robot": c.robot, "at": c.at, "until": c.until})
    return out


# --------------------------------------------------------------------------- behaviours

#: What the runtime builds of the IR is the plain IR (no pydantic on the run path); it
#: reads every IR object by attribute, so the plain and the pydantic IR are one type to it.
_EMPTY_VOCABULARY = cast("ir.Vocabulary", ir_plain.Vocabulary(name="soccer"))


def merged_vocabulary(
    vocabularies: Sequence[ir.Vocabulary], rulebook: RuleBook | None = None
) -> ir.Vocabulary:
    """One vocabulary with every name of the behaviour files' vocabularies (the first
    definition of a name wins). With a ``rulebook``, the same inputs give the same object
    (kept by the RuleBook, which caches by identity, so each condition compiles once
    across runs); without one, a new object each call."""
    distinct: list[ir.Vocabulary] = []
    for v in vocabularies:
        if all(v is not d and v != d for d in distinct):
            distinct.append(v)
    if not distinct:
        return _EMPTY_VOCABULARY
    if len(distinct) == 1:
        return distinct[0]

    def union(field: str) -> tuple:
        seen: dict[str, object] = {}
        for v in distinct:
            for item in getattr(v, field):
                seen.setdefault(item if isinstance(item, str) else item.name, item)
        return tuple(seen.values())

    def make() -> ir.Vocabulary:
        merged = ir_plain.Vocabulary(
            name="+".join(v.name for v in distinct),
            player_roles=union("player_roles"),
            symbols=union("symbols"),
            predicates=union("predicates"),
            quantities=union("quantities"),
            heuristics=union("heuristics"),
            primitives=union("primitives"),
        )
        return cast("ir.Vocabulary", merged)

    return make() if rulebook is None else rulebook.derived(tuple(distinct), make)


class RobotEntry(NamedTuple):
    """What a scenario says of one robot for the engine: ``commitments`` None means
    all of the behaviour files'; ``primitive`` replaces its policy by one primitive."""

    id: str
    team: str
    player_role: str
    commitments: tuple[str, ...] | None = None
    primitive: ir.PrimitiveCall | None = None


def robot_specs(
    robots: Sequence[RobotEntry],
    modules: Sequence[ir.Module],
    global_keys: tuple[str, ...] = (),
    rulebook: RuleBook | None = None,
) -> list[RobotSpec]:
    """One engine :class:`~runtime.engine.RobotSpec` per robot: its commitments, its
    policy and the organisational layer of the behaviour files (the merged vocabulary
    kept by ``rulebook``, if given). Raises :class:`ScenarioError` for a commitment no
    file defines."""
    vocabulary = merged_vocabulary([m.vocabulary for m in modules], rulebook)
    commitments = [c for m in modules for c in m.commitments]
    # the organisational layer (§3.2): the files' player-role rules, first file first;
    # the scenario's player role is what a robot keeps when no rule holds
    role_rules = tuple(
        RoleRule(x.player_role, x.condition) for m in modules for x in m.organisation
    )
    policies = tuple(p for m in modules for p in m.policies) if role_rules else ()
    names = {c.name for c in commitments}
    specs = []
    for i, r in enumerate(robots):
        if r.commitments is not None:
            unknown = [c for c in r.commitments if c not in names]
            if unknown:
                raise ScenarioError(
                    [
                        (
                            f"robots[{i}].commitments",
                            f"no commitment {', '.join(map(repr, unknown))} in the behaviour files",
                        )
                    ]
                )
            mine = tuple(c for c in commitments if c.name in r.commitments)
        else:
            mine = tuple(commitments)
        policy: ir.IndividualPolicy | None
        if r.primitive is not None:
            entry = ir_plain.PolicyEntry(primitive=cast("ir_plain.PrimitiveCall", r.primitive))
            policy = cast(
                "ir.IndividualPolicy",
                ir_plain.IndividualPolicy(player_role=r.player_role, entries=(entry,)),
            )
        else:
            policy = next((p for m in modules if (p := m.policy(r.player_role)) is not None), None)
        specs.append(
            RobotSpec(
                id=r.id,
                team=r.team,
                player_role=r.player_role,
                commitments=mine,
                policy=policy,
                vocabulary=vocabulary,
                policies=policies,
                role_rules=role_rules,
                global_keys=global_keys,
            )
        )
    return specs
