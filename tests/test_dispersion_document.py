"""The dispersion document is the core's: the TOML form users write validates against
``chutesim schema dispersions`` (the default file and every example in docs/dispersions.md),
the Python classes are checked against that schema at import, and every rule (parameters,
apply modes, the neutral mean, path/paths) is the core's, applied when an object is built."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chutesim import _core
from chutesim.errors import DispersionError
from chutesim.mc import distributions as dm
from chutesim.mc.dispersions import (
    APPLY_MODES,
    Dispersion,
    Dispersions,
    LogNormal,
    Normal,
    Samples,
    Triangular,
    TruncatedNormal,
    Uniform,
)
from chutesim.scenario.toml_io import parse_toml_text

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "dispersions.md"
DEFAULT = ROOT / "python" / "chutesim" / "data" / "dispersions_default.toml"


@pytest.fixture(scope="module")
def schema() -> dict[str, Any]:
    s: dict[str, Any] = json.loads(_core.json_schema("dispersions"))
    jsonschema.Draft202012Validator.check_schema(s)
    return s


def _toml_examples() -> list[str]:
    return re.findall(r"```toml\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_the_docs_have_toml_examples() -> None:
    assert len(_toml_examples()) >= 3


@pytest.mark.parametrize("k", range(len(_toml_examples())))
def test_every_toml_example_in_the_docs_validates_and_loads(
    k: int, schema: dict[str, Any], tmp_path: Path
) -> None:
    text = _toml_examples()[k]
    doc = parse_toml_text(text, f"{DOC.name} example {k}")
    jsonschema.validate(doc, schema)
    # Samples from a CSV file beside the TOML (the example's `winds.csv`).
    (tmp_path / "winds.csv").write_text("speed\n1.0\n2.0\n")
    (tmp_path / "example.toml").write_text(text)
    loaded = Dispersions.from_toml(tmp_path / "example.toml")
    assert len(loaded) == len(doc.get("dispersions", []))


def test_the_default_file_validates_as_written(schema: dict[str, Any]) -> None:
    doc = parse_toml_text(DEFAULT.read_text(encoding="utf-8"), str(DEFAULT))
    jsonschema.validate(doc, schema)
    d = Dispersions.default()
    jsonschema.validate(d.to_dict(), schema)
    jsonschema.validate(d.to_core_dict(), schema)
    # The schema refuses what the core refuses: an unknown key beside the parameters, an
    # unknown kind, a wrong apply mode.
    for key, value in [("bogus", 1), ("dist", "gauss"), ("apply", "add"), ("std", "wide")]:
        bad = json.loads(json.dumps(doc))
        bad["dispersions"][0][key] = value
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


def test_the_classes_are_the_cores_kinds(schema: dict[str, Any]) -> None:
    variants = schema["$defs"]["DispersionDoc"]["oneOf"]
    kinds = {v["properties"]["dist"]["const"] for v in variants}
    assert set(dm.KINDS) == kinds
    apply = schema["$defs"]["Apply"]
    assert set(APPLY_MODES) == {v["const"] for v in apply.get("oneOf", [])} | set(
        apply.get("enum", [])
    )


def test_a_class_that_drifts_from_the_core_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(Normal, "_params", ("mean", "sd"))
    with pytest.raises(TypeError, match="Normal"):
        dm._check_against_core()
    monkeypatch.setattr(Normal, "_params", ("mean", "std"))
    monkeypatch.setattr(dm, "_CLASSES", dm._CLASSES[:-1])
    with pytest.raises(TypeError, match="kinds"):
        dm._check_against_core()


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Normal(std=-1.0), "std"),
        (lambda: Normal(0.0), "std"),
        (lambda: Normal(std=math.inf), "std"),
        (lambda: Uniform(2.0, 1.0), "high"),
        (lambda: TruncatedNormal(std=1.0, low=1.0, high=0.0), "high"),
        (lambda: TruncatedNormal(0.0, 0.0, low=1.0), "mean"),
        (lambda: LogNormal(sigma=-0.1), "sigma"),
        (lambda: Triangular(0.0, 3.0, 2.0), "mode"),
        (lambda: Samples([]), "values"),
        (lambda: Samples([1.0, [2.0]]), "values"),
        (lambda: Samples([1.0, math.nan]), "values"),
    ],
)
def test_a_bad_parameter_is_refused_when_the_distribution_is_built(make: Any, field: str) -> None:
    with pytest.raises(DispersionError) as info:
        make()
    assert info.value.field == field


def test_the_rules_of_an_entry_are_the_cores_and_apply_when_it_is_built() -> None:
    # The neutral mean: 0 for delta, 1 for scale, none for absolute.
    assert Dispersion("release.mach", Normal(std=0.1)).resolved()["mean"] == 0.0
    assert Dispersion("release.mach", Normal(std=0.1), "scale").resolved()["mean"] == 1.0
    with pytest.raises(DispersionError, match="explicit `mean`") as info:
        Dispersion("release.mach", Normal(std=0.1), apply="absolute")
    assert info.value.field == "release.mach"
    with pytest.raises(DispersionError, match="apply") as info:
        Dispersion("release.mach", Normal(std=0.1), apply="add")
    assert info.value.field == "release.mach"
    # path / paths: exactly one.
    with pytest.raises(DispersionError) as info:
        Dispersion.from_dict({"path": "a.b", "paths": ["c"], "dist": "normal", "std": 1.0})
    assert info.value.field == "a.b"
    # A file's entry: unknown keys and kinds, values with csv, column without csv.
    for entry in [
        {"path": "a.b", "dist": "normal", "sd": 1.0},
        {"path": "a.b", "dist": "gauss", "std": 1.0},
        {"path": "a.b", "dist": "samples", "values": [1.0], "csv": "x.csv"},
        {"path": "a.b", "dist": "samples", "values": [1.0], "column": "x"},
    ]:
        with pytest.raises(DispersionError) as info:
            Dispersion.from_dict(entry)
        assert info.value.field == "a.b", entry


def test_a_stored_version_1_document_reads_as_the_same_set() -> None:
    d = Dispersions.default()
    nested = {
        "version": 1,
        "dispersions": [
            {
                "apply": e["apply"],
                "name": e["name"],
                **{k: e[k] for k in ("path", "paths") if k in e},
                "dist": {
                    "kind": e["dist"],
                    **{k: v for k, v in e.items() if k not in dm.TARGET_KEYS and k != "dist"},
                },
            }
            for e in d.to_core_dict()["dispersions"]
        ],
    }
    assert Dispersions.from_core_dict(nested).to_json() == d.to_json()
    assert Dispersions.from_core_dict(d.to_core_dict()).to_json() == d.to_json()


# ---------------------------------------------------------------------------------------------
# Properties: what the core accepts, the classes hold and write back unchanged; what it
# refuses, they refuse, naming the same field.

_NUM = st.one_of(
    st.floats(-1e3, 1e3, allow_nan=False),
    st.sampled_from([0.0, -1.0, 1.0, 1e300, -0.5]),
)


@st.composite
def _dist_docs(draw: Any) -> dict[str, Any]:
    kind = draw(st.sampled_from(sorted(dm.KINDS)))
    params, required = dm._core_kinds()[kind]
    doc: dict[str, Any] = {"dist": kind}
    for p in sorted(params - set(dm.KINDS[kind]._file_params)):
        if p not in required and p != "values" and draw(st.booleans()):
            continue
        if p == "values":
            doc[p] = draw(st.lists(_NUM, min_size=0, max_size=4))
        elif p == "pick":
            doc[p] = draw(st.sampled_from(["index", "random"]))
        elif p == "group":
            doc[p] = draw(st.sampled_from(["g", "h"]))
        else:
            doc[p] = draw(_NUM)
    return doc


def _core_field(text: str) -> str | None:
    try:
        _core.check_distribution(text)
    except DispersionError as exc:
        return exc.field
    return None


@settings(max_examples=300, deadline=None)
@given(_dist_docs(), st.sampled_from(APPLY_MODES))
def test_any_distribution_the_core_accepts_round_trips(doc: dict[str, Any], apply: str) -> None:
    refused = _core_field(json.dumps(doc))
    params = {k: v for k, v in doc.items() if k != "dist"}
    cls = dm.KINDS[doc["dist"]]
    if refused is not None:
        with pytest.raises(DispersionError) as info:
            cls(**params)
        assert info.value.field == refused
        return
    dist = cls(**params)
    written = dist.to_doc()  # the document as given, with the core's defaults filled in
    assert {**written, **doc} == written
    assert cls(**{k: v for k, v in written.items() if k != "dist"}) == dist
    entry = {"path": "release.mach", "apply": apply, **doc}
    try:
        _core.check_dispersion(json.dumps(entry))
    except DispersionError as exc:
        with pytest.raises(DispersionError) as info:
            Dispersion.from_dict(entry)
        assert info.value.field == exc.field == "release.mach"
        return
    d = Dispersion.from_dict(entry)
    assert d.dist == dist
    assert d.to_dict() == {**entry, **written}
    assert Dispersion.from_dict(d.to_dict()) == d


@settings(max_examples=25, deadline=None)
@given(st.lists(_dist_docs(), min_size=1, max_size=4))
def test_any_accepted_set_round_trips_through_toml(docs: list[dict[str, Any]]) -> None:
    import tempfile

    entries = []
    for k, doc in enumerate(docs):
        entry = {"path": f"release.p{k}", "apply": "delta", **doc}
        try:
            _core.check_dispersion(json.dumps(entry))
        except DispersionError:
            continue
        entries.append(entry)
    d = Dispersions.from_dict({"dispersions": entries})
    with tempfile.TemporaryDirectory() as tmp:
        back = Dispersions.from_toml(d.to_toml(Path(tmp) / "d.toml"))
    assert back == d
    assert back.to_dict() == d.to_dict()
    assert [{**e, **w} for e, w in zip(entries, d.to_dict()["dispersions"])] == d.to_dict()[
        "dispersions"
    ]


def test_a_set_refuses_two_inputs_of_one_name_when_built() -> None:
    a = Dispersion("release.mach", Normal(std=0.1))
    b = Dispersion("release.alt_m", Normal(std=1.0), name="release.mach")
    with pytest.raises(DispersionError, match="duplicate column name") as info:
        Dispersions([a, b])
    assert info.value.field == "release.alt_m"
    with pytest.raises(DispersionError, match="duplicate"):
        Dispersions([a]) + a
