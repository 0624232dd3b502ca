"""Small HTML builders for the panels (viser's add_html renders them as they are)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from html import escape

#: Status colours: (text and border, background).
GOOD = ("#1b7a33", "#e3f4e7")
BUSY = ("#9a6a00", "#fff4d6")
BAD = ("#b3261e", "#fde7e5")
QUIET = ("#555555", "#f1f1f1")

FONT = "font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: 12px"


def banner(title: str, lines: Iterable[str], colours: tuple[str, str], element_id: str = "") -> str:
    """A coloured box with a bold first line; `lines` are already HTML."""
    fg, bg = colours
    ident = f' id="{escape(element_id)}"' if element_id else ""
    body = "".join(f'<div style="margin-top:2px">{line}</div>' for line in lines)
    return (
        f'<div{ident} style="margin:4px 8px;padding:6px 10px;border-radius:6px;background:{bg};'
        f'border-left:6px solid {fg};font-size:13px;line-height:1.35">'
        f'<div style="color:{fg};font-weight:700;font-size:15px">{escape(title)}</div>{body}</div>'
    )


def table(rows: Sequence[Sequence[str]], header: Sequence[str] | None = None, align_right_from: int = 1) -> str:
    """A compact table of already-escaped cells; columns from `align_right_from` on are right-aligned (numbers)."""

    def row(cells: Sequence[str], tag: str) -> str:
        return (
            "<tr>"
            + "".join(
                f'<{tag} style="padding:1px 6px;text-align:{"right" if i >= align_right_from else "left"}">{c}</{tag}>'
                for i, c in enumerate(cells)
            )
            + "</tr>"
        )

    head = row(header, "th") if header else ""
    body = "".join(row(r, "td") for r in rows)
    return f'<table style="margin:2px 8px;border-collapse:collapse;{FONT}">{head}{body}</table>'


def note(text: str) -> str:
    """A line of small grey text."""
    return f'<div style="margin:2px 10px;color:#666;font-size:12px">{escape(text)}</div>'
