"""The IR as stable JSON (``relbeh compile --format json``) and its JSON Schema."""

from __future__ import annotations

import json

from relbeh_dsl import ir


def module_json(module: ir.Module, spans: bool = True) -> str:
    """The module as indented JSON; key order follows the model's field order."""
    data: object = module.model_dump(mode="json", exclude=None if spans else _SPAN_EXCLUDE)
    if not spans:
        data = strip_spans(data)
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


_SPAN_EXCLUDE = None


def strip_spans(data: object) -> object:
    """Drop every ``span`` key (source positions) from dumped IR data."""
    if isinstance(data, dict):
        return {k: strip_spans(v) for k, v in data.items() if k != "span"}
    if isinstance(data, list):
        return [strip_spans(v) for v in data]
    return data


def schema_json() -> str:
    """The JSON Schema of :class:`relbeh_dsl.ir.Module`."""
    schema = ir.Module.model_json_schema()
    schema["$id"] = f"https://relbeh.dev/schema/ir-{ir.IR_VERSION}.json"
    schema["title"] = f"relbeh IR {ir.IR_VERSION}"
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"
