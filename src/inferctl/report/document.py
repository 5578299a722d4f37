"""A self-contained HTML report: sections of text, tables and embedded PNG figures.

Figures are embedded as base64 PNG so that ``report.html`` is a single file a colleague
can open anywhere; every figure's underlying numbers go to ``results.json`` too.
"""

from __future__ import annotations

import base64
import html
import io
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import matplotlib as mpl

mpl.use("Agg")
from matplotlib.figure import Figure

__all__ = ["FigureBlock", "Section", "Table", "build_html", "html_id", "render_png"]


def html_id(text: str) -> str:
    """Return a valid HTML id for a figure name: ``"Fig. 4.14"`` -> ``"fig-4-14"``.

    Parameters
    ----------
    text : str
        Any text.

    Returns
    -------
    str
        Lower case letters, digits and hyphens, starting with a letter.
    """
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return slug if slug[:1].isalpha() else f"id-{slug}"


@dataclass(frozen=True)
class Table:
    """A table with a caption.

    Attributes
    ----------
    caption : str
        Caption.
    header : tuple of str
        Column headings.
    rows : tuple of tuple
        Cells: strings or numbers (floats formatted with ``fmt``).
    fmt : str
        Format of float cells.
    note : str
        Note printed below the table.
    """

    caption: str
    header: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    fmt: str = "{:.4g}"
    note: str = ""

    def to_html(self) -> str:
        """Render as an HTML table.

        Returns
        -------
        str
            The HTML.
        """

        def cell(v: Any) -> str:
            if isinstance(v, float):
                return html.escape(self.fmt.format(v))
            return html.escape(str(v))

        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.header)
        body = "".join(
            "<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in self.rows
        )
        note = f"<p class='note'>{html.escape(self.note)}</p>" if self.note else ""
        return (
            f"<div class='wide'><table><caption>{html.escape(self.caption)}</caption><thead><tr>{head}"
            f"</tr></thead><tbody>{body}</tbody></table></div>{note}"
        )


@dataclass(frozen=True)
class FigureBlock:
    """A rendered figure.

    Attributes
    ----------
    fig_id : str
        Id for cross-reference (e.g. ``"Fig. 4.6"``).
    caption : str
        Caption.
    png : bytes
        The PNG image.
    """

    fig_id: str
    caption: str
    png: bytes

    def to_html(self) -> str:
        """Render as an HTML figure with the PNG embedded.

        Returns
        -------
        str
            The HTML.
        """
        b64 = base64.b64encode(self.png).decode("ascii")
        return (
            f"<figure id='{html_id(self.fig_id)}'><img alt='{html.escape(self.caption)}' "
            f"src='data:image/png;base64,{b64}'/><figcaption><b>{html.escape(self.fig_id)}.</b> "
            f"{html.escape(self.caption)}</figcaption></figure>"
        )


def render_png(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render a matplotlib figure to PNG bytes.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    dpi : int
        Resolution.

    Returns
    -------
    bytes
        The PNG.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


@dataclass
class Section:
    """A report section: heading and an ordered list of HTML blocks.

    Attributes
    ----------
    title : str
        Heading.
    blocks : list of str
        HTML blocks in order.
    """

    title: str
    blocks: list[str] = field(default_factory=list)

    def text(self, paragraph: str) -> None:
        """Append a paragraph (plain text, escaped).

        Parameters
        ----------
        paragraph : str
            The text.
        """
        self.blocks.append(f"<p>{html.escape(paragraph)}</p>")

    def table(self, table: Table) -> None:
        """Append a table.

        Parameters
        ----------
        table : Table
            The table.
        """
        self.blocks.append(table.to_html())

    def figure(self, fig_id: str, caption: str, fig: Figure) -> None:
        """Render and append a figure.

        Parameters
        ----------
        fig_id : str
            Id, e.g. ``"Fig. 5.5"``.
        caption : str
            Caption.
        fig : matplotlib.figure.Figure
            The figure.
        """
        self.blocks.append(FigureBlock(fig_id, caption, render_png(fig)).to_html())


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1180px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #345;padding-bottom:.2em}h2{margin-top:2em;color:#234}
table{border-collapse:collapse;margin:1em 0}caption{font-weight:600;text-align:left;padding:.3em 0}
td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eef2f6}
td:first-child,th:first-child{text-align:left}
figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:.92em;color:#444}
.note{font-size:.9em;color:#555}.meta{color:#666;font-size:.9em}
.lead{border:2px solid #345;border-radius:6px;padding:.4em 1em;margin:.6em 0 1em;background:#f7f9fb}
.lead h2{margin:.2em 0 .3em}.lead p{margin:.35em 0}.lead table{margin:.3em 0;font-size:.86em}
.lead td,.lead th{padding:.15em .5em}
.cols{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}.cols .wide{flex:0 1 auto}
.warn{color:#c00000;font-weight:bold}.lead ul{margin:.2em 0;padding-left:1.2em}
.wide{overflow-x:auto;max-width:100%}
"""


def build_html(title: str, sections: list[Section], *, meta: str = "", lead: str = "") -> str:
    """Assemble the full HTML document.

    Parameters
    ----------
    title : str
        Document title.
    sections : list of Section
        The sections, in order (a table of contents links them).
    meta : str
        Line printed under the title.
    lead : str
        HTML block shown first, above the table of contents (the answer of the run).

    Returns
    -------
    str
        The HTML document.
    """
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    toc = "".join(
        f"<li><a href='#s{k}'>{html.escape(s.title)}</a></li>" for k, s in enumerate(sections)
    )
    body = "".join(
        f"<h2 id='s{k}'>{html.escape(s.title)}</h2>" + "".join(s.blocks)
        for k, s in enumerate(sections)
    )
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><p class='meta'>Generated {stamp}. {html.escape(meta)}</p>"
        f"{lead}<ol>{toc}</ol>{body}</body></html>"
    )
