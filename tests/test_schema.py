"""The JSON Schemas generated from the core's types (`chutesim schema`), checked with an
independent validator (jsonschema)."""

from __future__ import annotations

import copy
import json

import jsonschema
import pytest

from chutesim import _core
from chutesim.cli import app as cli
from chutesim.mc.dispersions import Dispersions


@pytest.fixture(scope="module")
def scenario_schema() -> dict:
    return json.loads(_core.json_schema("scenario"))


def test_the_default_scenario_validates(default_scenario, scenario_schema: dict) -> None:
    jsonschema.Draft202012Validator.check_schema(scenario_schema)
    jsonschema.validate(json.loads(default_scenario.to_json()), scenario_schema)


@pytest.mark.parametrize(
    "where",
    [(), ("release",), ("end",), ("stages", 1), ("stages", 1, "normal_force"), ("events", 0)],
)
def test_an_unknown_key_is_rejected_anywhere(
    default_scenario, scenario_schema: dict, where: tuple
) -> None:
    doc = json.loads(default_scenario.to_json())
    node = doc
    for k in where:
        node = node[k]
    node["bogus_field"] = 1.0
    # (Inside a tagged variant the validator reports the oneOf failure, not the key.)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, scenario_schema)
    del node["bogus_field"]
    jsonschema.validate(doc, scenario_schema)


def test_wrong_types_and_unknown_variants_are_rejected(
    default_scenario, scenario_schema: dict
) -> None:
    base = json.loads(default_scenario.to_json())
    bad = copy.deepcopy(base)
    bad["release"]["mach"] = "fast"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, scenario_schema)
    bad = copy.deepcopy(base)
    bad["stages"][1]["normal_force"]["kind"] = "nope"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, scenario_schema)


def test_the_default_dispersion_set_validates() -> None:
    schema = json.loads(_core.json_schema("dispersions"))
    doc = json.loads(Dispersions.default().to_json())
    jsonschema.validate(doc, schema)
    doc["dispersions"][0]["bogus"] = 1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema)


def test_cli_schema_prints_the_core_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(_core.json_schema("scenario"))
    assert cli.main(["schema", "dispersions"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "DispersionSetDoc"
    assert cli.main(["schema", "nope"]) == 2
