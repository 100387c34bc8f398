"""The plain IR (``relbeh_dsl.ir_plain``) against the pydantic IR it is generated from.

The compiler lowers into and checks the plain classes; ``compile`` converts them into
the pydantic models, ``validate`` does not (issue 10 §5: importing pydantic alone costs
about 7x ``python -c pass``). These tests hold the two together: the generated module is
current, each class has its model's fields and defaults, and checking without the
pydantic IR gives exactly the diagnostics of compiling with it, on every shipped file
and every broken fixture.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
from pydantic import BaseModel

from relbeh_dsl import generate, ir, ir_plain
from relbeh_dsl.compiler import SourceError, compile_file, to_pydantic

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted(
    {
        *ROOT.glob("behaviours/*.rb"),
        *ROOT.glob("examples/**/*.rb"),
        *ROOT.glob("tests/errors/*.rb"),
        *ROOT.glob("relbeh_dsl/vocabularies/*.rb"),
    }
)
MODELS = [
    v
    for v in vars(ir).values()
    if isinstance(v, type) and issubclass(v, BaseModel) and v.__module__ == ir.__name__
]


def test_the_plain_module_is_generated_from_the_current_ir(capsys):
    assert generate.main(["--check"]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("model", [m for m in MODELS if m.__name__ != "_Frozen"], ids=str)
def test_each_plain_class_has_its_models_fields_and_defaults(model):
    plain = getattr(ir_plain, model.__name__)
    assert plain.field_names == tuple(model.model_fields)
    params = inspect.signature(plain).parameters
    for name, info in model.model_fields.items():
        default = params[name].default
        if info.is_required():
            assert default is inspect.Parameter.empty, name
        else:  # a plain default converts to the model's own
            converted = (
                to_pydantic_value(default, info.default)
                if isinstance(default, ir_plain.Frozen)
                else default
            )
            assert converted == info.default, name


def to_pydantic_value(value: ir_plain.Frozen, like: BaseModel) -> BaseModel:
    return type(like).model_validate(value, from_attributes=True)


def test_the_plain_classes_are_frozen_and_compare_by_value():
    a = ir_plain.RoleIs(role="kicker")
    assert a == ir_plain.RoleIs(role="kicker") and hash(a) == hash(ir_plain.RoleIs(role="kicker"))
    assert a != ir_plain.RoleIs(role="receiver") and a != ir_plain.PlayerRoleIs(
        player_role="kicker"
    )
    with pytest.raises(AttributeError):
        a.role = "receiver"  # type: ignore[misc]
    assert a.model_copy(update={"role": "receiver"}) == ir_plain.RoleIs(role="receiver")
    with pytest.raises(TypeError):
        a.model_copy(update={"nope": 1})


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_checking_alone_gives_the_diagnostics_of_compiling(path):
    try:
        full = compile_file(path)
    except SourceError:
        with pytest.raises(SourceError):
            compile_file(path, to_ir=False)
        return
    checked = compile_file(path, to_ir=False)
    assert checked.diagnostics == full.diagnostics
    assert checked.ok == full.ok
    assert checked.module is None
    assert (checked.checked is None) == (full.module is None)
    if full.module is not None:
        assert checked.checked == full.checked
        assert to_pydantic(checked.checked) == full.module
        # the conversion validated every value: the JSON form reads back the same
        assert ir.Module.model_validate_json(full.module.model_dump_json()) == full.module


@pytest.mark.parametrize("path", [p for p in FILES if "errors" not in p.parts], ids=str)
def test_node_data_of_either_realisation_is_the_models_json_dump(path):
    # what crosses a process boundary (runtime/deploy) is the same for plain and pydantic
    from relbeh_dsl.ir_common import node_data

    result = compile_file(path)
    assert result.module is not None and result.checked is not None, path
    assert node_data(result.checked) == result.module.model_dump(mode="json")
    assert node_data(result.module) == result.module.model_dump(mode="json")
