"""The README and docs/explore.md give one verdict on the explorer's 100 ms target, from the
same measurements (issue 22, section 4: they disagreed)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VERDICT = "met on an idle machine and missed on a loaded one"


def _text(name: str) -> str:
    return " ".join((ROOT / name).read_text(encoding="utf-8").split())


def _figures(text: str, label: str) -> list[tuple[str, ...]]:
    """Every (min, median, p95) quoted in ``text`` after ``label``."""
    pat = label + r".{0,120}?min ([\d.]+), median ([\d.]+), p95 ([\d.]+) ms"
    return re.findall(pat, text)


def test_readme_and_explore_doc_agree_on_the_latency_target() -> None:
    readme, doc = _text("README.md"), _text("docs/explore.md")
    for text in (readme, doc):
        assert VERDICT in text
        assert "not yet shown" not in text and "100 ms: met)" not in text
    idle = ("33.9", "50.3", "80.4")
    assert idle in _figures(readme, "idle") and idle in _figures(doc, "Idle")
    loaded = re.search(r"load 13: median ([\d.]+), p95 ([\d.]+) ms", readme)
    assert loaded is not None
    assert f"median {loaded[1]}, p95 {loaded[2]} ms: missed" in doc
