"""The JSON Schemas of run.json and metrics.json (``stickslip.common.schemas``) hold for what a run writes, and
reject what a reader could not use."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest

from stickslip.common.schemas import SCHEMAS, load_schema
from stickslip.common.validation import ParameterError


def test_the_schemas_are_valid_json_schemas() -> None:
    for name in SCHEMAS:
        jsonschema.Draft202012Validator.check_schema(load_schema(name))
    with pytest.raises(ParameterError, match="schema 'nope'; allowed: metrics, run"):
        load_schema("nope")


def test_a_closed_loop_run_and_a_sweep_write_files_that_hold(translate_run: Path, tmp_path: Path) -> None:
    run = json.loads((translate_run / "run.json").read_text())
    metrics = json.loads((translate_run / "metrics.json").read_text())
    jsonschema.validate(run, load_schema("run"))
    jsonschema.validate(metrics, load_schema("metrics"))
    from stickslip.runs.sweep import sweep

    sweep("drive", grid={"mu": "0.2,0.3"}, options={"t_end": 0.3, "t_steady": 0.1}, workers=1, out=tmp_path / "s",
          show_progress=False)  # fmt: skip
    jsonschema.validate(json.loads((tmp_path / "s" / "run.json").read_text()), load_schema("run"))


@pytest.mark.parametrize(
    ("which", "change"),
    [
        ("run", lambda d: d.pop("status")),
        ("run", lambda d: d.update(status="done")),
        ("run", lambda d: d["files"].append({"path": "x", "size": -1, "sha256": "0" * 64})),
        ("metrics", lambda d: d["neural"]["translation"].update(iae="nan")),
        ("metrics", lambda d: d["neural"]["translation"].pop("iae")),
        ("metrics", lambda d: d["fixed"]["rotation"].update(saturated_fraction=1.5)),
        ("metrics", lambda d: d.update(other={"translation": {}, "rotation": {}})),
    ],
)
def test_what_a_reader_could_not_use_is_rejected(translate_run: Path, which: str, change) -> None:  # type: ignore[no-untyped-def]
    data = copy.deepcopy(json.loads((translate_run / f"{which}.json").read_text()))
    change(data)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, load_schema(which))
