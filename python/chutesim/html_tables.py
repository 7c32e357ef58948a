"""Small HTML helpers shared by the reports and the notebook views: escaping, numbers in
cells, tables."""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence
from typing import Any

from chutesim.formatting import format_cell

__all__ = ["Raw", "escape", "number", "table"]


def escape(text: Any) -> str:
    return html.escape(str(text), quote=True)


def number(v: Any, fmt: str = ".4g") -> str:
    return format_cell(v, fmt, escape)


class Raw:
    """A table cell already in HTML."""

    def __init__(self, html_text: str) -> None:
        self.html = html_text


def table(
    header: Sequence[str], rows: Iterable[Sequence[Any]], numeric: Sequence[bool] | None = None
) -> str:
    """A table; cells are escaped unless given as :class:`Raw`."""
    num = list(numeric) if numeric is not None else [False] * len(header)
    out = [
        '<table class="cs">',
        "<tr>" + "".join(f"<th>{escape(h)}</th>" for h in header) + "</tr>",
    ]
    for row in rows:
        cells = []
        for k, cell in enumerate(row):
            text = cell.html if isinstance(cell, Raw) else escape(cell)
            cls = ' class="n"' if k < len(num) and num[k] else ""
            cells.append(f"<td{cls}>{text}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)
