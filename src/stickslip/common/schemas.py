"""JSON Schemas (draft 2020-12) of the files a run writes, installed with the package: ``run.json`` (every run's
manifest) and ``metrics.json`` (a closed-loop scenario's metrics). Validate with the ``jsonschema`` package::

    import json, jsonschema
    from stickslip.common.schemas import load_schema

    jsonschema.validate(json.load(open("results/translate/run.json")), load_schema("run"))
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from stickslip.common.validation import ParameterError

__all__ = ["SCHEMAS", "load_schema"]

SCHEMAS = ("metrics", "run")
"""Names of the installed schemas (``stickslip/schemas/<name>.schema.json``)."""


def load_schema(name: str) -> dict[str, Any]:
    """The JSON Schema of the file ``<name>.json`` (``"run"`` or ``"metrics"``) as a dict."""
    if name not in SCHEMAS:
        raise ParameterError(f"schema {name!r}; allowed: {', '.join(SCHEMAS)}")
    text = (resources.files("stickslip") / "schemas" / f"{name}.schema.json").read_text(encoding="utf-8")
    return json.loads(text)
