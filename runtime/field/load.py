"""Loading a field scenario without pydantic: into the generated plain models.

:func:`load_scenario` and :func:`scenario_from_data` validate into
:mod:`runtime.field.scenario_plain`, generated from the pydantic models of
:mod:`runtime.field.scenario` (the one definition of every key); a file the plain
loader cannot vouch for is validated by those models, which report its problems
(:func:`runtime.scenario.validate`). The runtime reads a scenario by attribute, so a
plain scenario and a pydantic one run alike.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from relbeh_dsl import ir_plain
from runtime.quantities import check_quantity
from runtime.scenario import ScenarioError, read_toml, validate

if TYPE_CHECKING:
    from relbeh_dsl import ir
    from runtime.field.scenario import PrimitiveSpec, Scenario


def load_scenario(
    path: str | Path,
    overrides: Sequence[str] = (),
    check_files: bool = True,
    content: bytes | None = None,
) -> Scenario:
    """Read, override and validate a field scenario file; raises :class:`ScenarioError`.

    ``content``: the file's bytes, when the caller has read them already (the CLI reads
    every input through one size-capped reader)."""
    path = Path(path)
    return scenario_from_data(
        read_toml(path, content),
        overrides,
        base_dir=path.parent,
        file=str(path),
        check_files=check_files,
    )


def scenario_from_data(
    data: dict[str, Any],
    overrides: Sequence[str] = (),
    *,
    base_dir: str | Path = "",
    file: str = "",
    check_files: bool = True,
) -> Scenario:
    """Validate raw scenario data (a parsed TOML table) with ``overrides`` applied:
    a :mod:`runtime.field.scenario_plain` scenario (read like the pydantic one)."""
    # imported here, not above: the generator of scenario_plain imports this module
    from runtime.field.scenario_plain import Scenario as PlainScenario

    plain: Any = PlainScenario  # a plain model: see runtime.scenario.validate
    scenario = validate(
        plain, data, overrides, base_dir=base_dir, file=file, check_files=check_files
    )
    return cast("Scenario", scenario)


def check_until(value: float, key: str = "--until") -> float:
    """A run length given outside the file (``--until``): a positive, finite time within
    the bound of every scenario duration; raises :class:`ScenarioError` naming ``key``.
    A plain number is checked here; anything else, or a bad value, by pydantic's
    ``Annotated[Duration, Field(gt=0)]`` (its message)."""
    if type(value) in (int, float) and math.isfinite(value) and value > 0:
        try:
            return float(check_quantity("time", float(value)))
        except ValueError:
            pass
    from typing import Annotated

    from pydantic import Field, TypeAdapter, ValidationError

    from runtime.units import Duration

    try:
        return float(TypeAdapter(Annotated[Duration, Field(gt=0)]).validate_python(value))
    except ValidationError as exc:
        msg = exc.errors()[0]["msg"].removeprefix("Value error, ")
        raise ScenarioError([(key, msg)]) from None


_HEURISTIC_NAMES = ("pass_target", "pass_partner", "receive_position", "pass_target_direct")


def primitive_call(
    spec: PrimitiveSpec, vocabulary: ir.Vocabulary | None = None
) -> ir.PrimitiveCall:
    """The IR call of a scenario's ``primitive`` entry (in the plain IR)."""
    heuristics = {h.name for h in vocabulary.heuristics} if vocabulary else set(_HEURISTIC_NAMES)
    heuristics |= set(_HEURISTIC_NAMES)
    args: list[Any] = []
    for a in spec.args:
        if isinstance(a, (list, tuple)) and len(a) == 2:
            args.append(ir_plain.PointLiteral(x=float(a[0]), y=float(a[1])))
        elif isinstance(a, (int, float)) and not isinstance(a, bool):
            args.append(ir_plain.Number(value=float(a)))
        elif isinstance(a, str):
            args.append(
                ir_plain.HeuristicRef(name=a) if a in heuristics else ir_plain.SymbolRef(name=a)
            )
        else:
            raise ScenarioError([("primitive.args", f"cannot use {a!r} as a primitive argument")])
    # the plain IR, read by the runtime as the pydantic IR (no pydantic on the run path)
    return cast("ir.PrimitiveCall", ir_plain.PrimitiveCall(name=spec.name, args=tuple(args)))
