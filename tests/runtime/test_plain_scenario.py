"""The plain scenario models (``runtime.field.scenario_plain``) against the pydantic
models they are generated from (issue 17: ``relbeh run`` loads a scenario without
pydantic).

The plain loader may give up on any input (pydantic then decides and reports), but
whatever it accepts, pydantic must accept with the very same values, types included;
and what pydantic refuses, it must refuse. These tests hold that on every shipped field
scenario, on each key of them set to awkward values, and on generated inputs; they
also check the generated module is current and each class has its model's fields.
"""

from __future__ import annotations

import copy
import pickle
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel, ValidationError

from runtime.field import generate, scenario_plain
from runtime.field.load import scenario_from_data
from runtime.field.scenario import Scenario
from runtime.plain_models import REQUIRED, PlainModel
from runtime.scenario import ScenarioError, problems_of, with_overrides

ROOT = Path(__file__).resolve().parents[2]


def _field_scenarios() -> list[Path]:
    out = []
    for p in sorted((ROOT / "scenarios").glob("*.toml")):
        data = tomllib.loads(p.read_text("utf-8"))
        if data.get("world", "field") == "field":
            out.append(p)
    return out


SCENARIOS = _field_scenarios()


def _data(path: Path) -> dict[str, Any]:
    data = tomllib.loads(path.read_text("utf-8"))
    data.pop("world", None)
    data["base_dir"] = str(path.parent)
    return data


def _same(a: Any, b: Any) -> bool:
    """Equal values of equal types, all the way down (``1 == 1.0`` is not enough)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _agree(data: Any) -> str:
    """Plain and pydantic on one input: "accepted" (both, same values), "refused"
    (pydantic refuses; plain must too), or "deferred" (plain gave up, pydantic accepts)."""
    plain = scenario_plain.Scenario.plain_validate(copy.deepcopy(data))
    try:
        model = Scenario.model_validate(copy.deepcopy(data))
    except ValidationError:
        assert plain is None, f"plain accepted what pydantic refuses: {data!r}"
        return "refused"
    if plain is None:
        return "deferred"
    assert _same(plain.model_dump(), model.model_dump()), data
    assert _same(
        plain.model_dump(mode="json", by_alias=True), model.model_dump(mode="json", by_alias=True)
    )
    return "accepted"


def test_the_plain_module_is_generated_from_the_current_models(capsys):
    assert generate.main(["--check"]) == 0, capsys.readouterr().err


def _all_models(model: type[BaseModel]) -> list[type[BaseModel]]:
    return generate._models(model)


@pytest.mark.parametrize("model", _all_models(Scenario), ids=lambda m: m.__name__)
def test_each_plain_class_has_its_models_fields_and_defaults(model):
    plain = getattr(scenario_plain, model.__name__)
    assert issubclass(plain, PlainModel)
    assert [f[0] for f in plain.FIELDS] == list(model.model_fields)
    made = plain() if all(f[3] is not REQUIRED for f in plain.FIELDS) else None
    for (name, key, _kind, default), (mname, info) in zip(
        plain.FIELDS, model.model_fields.items(), strict=True
    ):
        assert name == mname and key == (info.alias or name)
        if info.is_required():
            assert default is REQUIRED
        elif info.default_factory is not None:
            assert default == info.default_factory()
        elif isinstance(info.default, BaseModel):
            assert _same(default.model_dump(), info.default.model_dump()), name
        else:
            assert _same(default, info.default), name
    if made is not None:  # a section with every key defaulted: both defaults dump alike
        assert _same(made.model_dump(), model().model_dump())


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_shipped_scenario_loads_plainly_with_the_models_values(path):
    assert _agree(_data(path)) == "accepted"


#: values for any key: each of a kind the plain loader must take or leave as pydantic does
AWKWARD = [
    0,
    1,
    -1,
    2.5,
    -0.0,
    1e300,
    10**30,
    float("inf"),
    float("nan"),
    True,
    False,
    "",
    "x",
    "1",
    "true",
    "50cm",
    "2s",
    "30deg",
    "1.2m/s",
    "9 furlongs",
    None,
    [],
    [1, 2],
    [1, 2, 3],
    ["a", "b"],
    {},
    {"x": 1},
]


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            if k != "base_dir":
                out.append((*prefix, k))
                out.extend(_paths(v, (*prefix, k)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.append((*prefix, i))
            out.extend(_paths(v, (*prefix, i)))
    return out


def _set(data: Any, path: tuple, value: Any) -> Any:
    data = copy.deepcopy(data)
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return data


#: the keys of the pass scenario, plus a section of every kind it leaves at its default
_BASE = {
    **_data(ROOT / "scenarios" / "pass.toml"),
    "radio": {
        "latency": [0.1, 0.2],
        "burst": {"mean_good": 5, "loss": 0.5},
        "partition": [{"from": 1, "until": 2, "groups": [["defender"], ["attacker"]]}],
        "crash": [{"robot": "attacker", "at": 1.0, "kind": "silent"}],
    },
    "noise": {"on": {"vision": True}, "teammate_via": "world", "front_fov": "30deg"},
    "attack": {"blue": -1},
    "field": {"length": "9m", "width": 4.5},
    "receive_positions": [[3, 1.2]],
    "physics": {"substeps": 2, "kicker": {"controlled": True}},
}


def test_the_base_of_the_awkward_values_is_accepted():
    assert _agree(_BASE) == "accepted"


@pytest.mark.parametrize("path", _paths(_BASE), ids=lambda p: ".".join(map(str, p)))
def test_each_key_set_to_awkward_values_is_taken_or_left_as_pydantic_does(path):
    seen = {_agree(_set(_BASE, path, v)) for v in AWKWARD}
    assert seen <= {"accepted", "refused", "deferred"}


_scalar = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.sampled_from(["", "x", "1cm", "3s", "0.5", "90deg", "NA", "kalman", "radio"]),
    st.none(),
)
_value = st.recursive(
    _scalar,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=2)
    ),
    max_leaves=6,
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(_paths(_BASE)), _value), min_size=1, max_size=3))
def test_generated_changes_are_taken_or_left_as_pydantic_does(changes):
    data = _BASE
    for path, value in changes:
        try:
            data = _set(data, path, value)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier change replaced the table this path runs through
    _agree(data)


def test_a_bad_scenario_gets_pydantics_problems():
    data = _set(_BASE, ("field", "length"), "9s")
    data = _set(data, ("robots", 0, "pose"), [1, 2])
    with pytest.raises(ScenarioError) as plain:
        scenario_from_data({k: v for k, v in data.items() if k != "base_dir"}, file="f.toml")
    with pytest.raises(ValidationError) as model:
        Scenario.model_validate(data)
    assert plain.value.problems == problems_of(model.value)
    assert plain.value.file == "f.toml"
    assert plain.value.problems[0] == (
        "field.length",
        "unit 's' is not a length unit (use m, cm, mm)",
    )


def test_plain_scenarios_pickle_compare_and_take_overrides():
    sc = scenario_from_data({k: v for k, v in _BASE.items() if k != "base_dir"}, check_files=False)
    assert isinstance(sc, scenario_plain.Scenario)
    assert pickle.loads(pickle.dumps(sc)) == sc
    assert hash(pickle.loads(pickle.dumps(sc))) == hash(sc)
    moved = with_overrides(sc, ["field.length=10", "robots.attacker.pose=[1, 1, 0]"])
    assert isinstance(moved, scenario_plain.Scenario)
    assert moved.field.length == 10.0 and moved.robots[1].pose == (1.0, 1.0, 0.0)
    assert moved != sc and moved.radio == sc.radio
    with pytest.raises(AttributeError):
        sc.name = "other"  # type: ignore[misc]
