"""The report kit: what every report of fe_update shares.

- **figures**: :func:`figure_png` (a matplotlib figure -> PNG bytes; the figure is closed),
  :func:`write_pngs` and :func:`finish_axes` (labels, grid, legend in one call);
- **HTML**: :data:`CSS` and :func:`page` (the one self-contained page shell: inline CSS, images
  as base64 data URIs, no scripts or remote resources), :class:`Section` (a titled part of a
  page), :func:`html_table` and :func:`figure_html`;
- **xlsx**: :func:`write_xlsx` (sheets of one or more titled :class:`Block` tables).

Report writers build their sections and tables with these and fill the folder they are given;
the commands stage that folder (:func:`fe_update.outputs.staged_folder`). The Agg backend is
chosen once, in :mod:`fe_update.report` (this module's package).
"""

from __future__ import annotations

import base64
import html
import io
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

#: the stylesheet of every report page (inline; the page loads nothing)
CSS = """
body{font-family:Helvetica,Arial,sans-serif;margin:2em auto;max-width:1100px;color:#222;
padding:0 1em}
h1{font-size:1.6em;border-bottom:2px solid #1f6fb5;padding-bottom:.2em}
h2{font-size:1.2em;margin-top:1.6em;color:#1f6fb5}
h3{font-size:1em;margin-top:1.2em}
table{border-collapse:collapse;font-size:.8em;margin:.6em 0}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#eef3f8} td:first-child,th:first-child{text-align:left}
figure{margin:1em 0} figcaption{font-size:.85em;color:#555}
img{max-width:100%} .note{font-size:.85em;color:#7a4b00}
.def{background:#f6f6f6;padding:.6em;border-left:3px solid #888}
"""


def escape(text) -> str:
    """HTML-escaped ``str(text)`` (quotes too)."""
    return html.escape(str(text))


# --------------------------------------------------------------------------- figures


def figure_png(fig: plt.Figure, dpi: int = 110, tight_bbox: bool = False) -> bytes:
    """PNG bytes of ``fig`` at ``dpi``; the figure is closed.

    ``tight_bbox`` crops to the drawn content (``bbox_inches="tight"``); otherwise the figure
    keeps its size (its layout is the caller's: ``tight_layout`` or ``constrained``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight" if tight_bbox else None)
    plt.close(fig)
    return buf.getvalue()


def write_pngs(pngs: Mapping[str, bytes], folder: str | os.PathLike,
               suffix: str = ".png") -> dict[str, Path]:
    """Write each ``name -> PNG bytes`` as ``folder/<name><suffix>`` (``folder`` is made if
    missing); returns ``name -> path``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, data in pngs.items():
        out[name] = folder / f"{name}{suffix}"
        out[name].write_bytes(data)
    return out


def finish_axes(ax, xlabel: str | None = None, ylabel: str | None = None,
                title: str | None = None, *, title_size: float | None = None,
                legend: float | None = None, grid: float | None = 0.3) -> None:
    """Label ``ax`` and optionally draw a grid (alpha ``grid``) and a legend (font size
    ``legend``) — the lines every plot of the reports ends with."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title, fontsize=title_size)
    if grid is not None:
        ax.grid(alpha=grid)
    if legend is not None:
        ax.legend(fontsize=legend)


def data_uri(png: bytes) -> str:
    """``data:image/png;base64,...`` of PNG bytes (the page stays one file)."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def figure_html(name: str, png: bytes, caption: str | None = None) -> str:
    """An embedded image; with a caption, inside ``<figure>`` with ``<figcaption>``."""
    img = f'<img alt="{escape(name)}" src="{data_uri(png)}">'
    if caption is None:
        return img
    return f"<figure>{img}<figcaption>{escape(caption)}</figcaption></figure>"


# --------------------------------------------------------------------------- HTML


def html_table(df: pd.DataFrame, float_format: str = ".6g", index: bool = False,
               na_rep: str = "nan") -> str:
    """An HTML table of ``df`` (escaped), floats written with ``float_format``."""
    return df.to_html(index=index, float_format=lambda v: format(v, float_format), border=0,
                      na_rep=na_rep, escape=True)


def paragraph(text: str, css_class: str | None = None) -> str:
    cls = f' class="{css_class}"' if css_class else ""
    return f"<p{cls}>{escape(text)}</p>"


def bullet_list(items: Iterable[str]) -> str:
    return "<ul>" + "".join(f"<li>{escape(i)}</li>" for i in items) + "</ul>"


@dataclass(frozen=True)
class Section:
    """A titled part of a page: ``<h{level}>title</h{level}>`` then ``parts`` (HTML strings)
    and the ``subsections`` (one level deeper)."""

    title: str
    parts: Sequence[str] = ()
    subsections: Sequence[Section] = ()
    level: int = 2

    def render(self) -> list[str]:
        out = [f"<h{self.level}>{escape(self.title)}</h{self.level}>", *self.parts]
        for sub in self.subsections:
            out += Section(sub.title, sub.parts, sub.subsections, self.level + 1).render()
        return out


def page(title: str, body: Iterable[str | Section], heading: str | None = None) -> str:
    """The self-contained report page: ``<title>``, the inline :data:`CSS`, an ``<h1>``
    (``heading``, default ``title``) and the body (HTML strings and sections, in order)."""
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             f"<title>{escape(title)}</title><style>{CSS}</style></head><body>",
             f"<h1>{escape(heading if heading is not None else title)}</h1>"]
    for item in body:
        parts += item.render() if isinstance(item, Section) else [item]
    parts.append("</body></html>")
    return "\n".join(parts)


def write_text(path: str | os.PathLike, text: str) -> Path:
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- xlsx


@dataclass(frozen=True)
class Block:
    """One table of a sheet, with an optional title in the row above its header."""

    frame: pd.DataFrame
    title: str | None = None
    index: bool = False


def _write_blocks(xl: pd.ExcelWriter, sheet: str, blocks: Sequence[Block]) -> None:
    """Blocks one below the other: title row, header row, data rows, one empty row."""
    row = 0
    for b in blocks:
        if b.title is not None:
            pd.DataFrame({"title": [b.title]}).to_excel(xl, sheet_name=sheet, index=False,
                                                        header=False, startrow=row)
            row += 1
        b.frame.to_excel(xl, sheet_name=sheet, index=b.index, startrow=row)
        row += len(b.frame) + 2


def write_xlsx(path: str | os.PathLike,
               sheets: Mapping[str, pd.DataFrame | Block | Sequence[Block]]) -> Path:
    """Write an Excel workbook (openpyxl): each sheet a DataFrame (no index), a :class:`Block`
    or several blocks stacked."""
    path = Path(path)
    with pd.ExcelWriter(path, engine="openpyxl") as xl:
        for name, content in sheets.items():
            if isinstance(content, pd.DataFrame):
                content = [Block(content)]
            elif isinstance(content, Block):
                content = [content]
            _write_blocks(xl, name, content)
    return path
