"""Every scenario example in docs/scenario-format.md is a file chutesim reads: the complete one
flies, and each fragment is valid TOML."""

from __future__ import annotations

import re
import shutil
from importlib.resources import files
from pathlib import Path

import pytest

import chutesim
from chutesim.scenario.toml_io import parse_toml_text

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenario-format.md"
BLOCKS = re.findall(r"```toml\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)


def test_the_page_has_its_examples() -> None:
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("block", BLOCKS)
def test_every_fragment_is_toml(block: str) -> None:
    assert parse_toml_text(block, "docs/scenario-format.md")


def test_the_complete_example_flies(tmp_path: Path) -> None:
    (full,) = [b for b in BLOCKS if "[[events]]" in b and "[release]" in b]
    data = files("chutesim.data").joinpath("notional_laydown")
    for name in ("forebody_CA.csv", "forebody_CN.csv", "forebody_Cm.csv"):
        with data.joinpath(name).open("rb") as src, open(tmp_path / name, "wb") as dst:
            shutil.copyfileobj(src, dst)
    path = tmp_path / "scenario.toml"
    path.write_text(full, encoding="utf-8")
    traj = chutesim.simulate(chutesim.Scenario.from_toml(path))
    assert traj.status == "impact"
