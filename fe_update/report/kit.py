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
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Self

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from fe_update.report import numbers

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
.summary{background:#f3f7fb;border-left:4px solid #1f6fb5;padding:.4em 1em;margin:1em 0}
.summary p{margin:.45em 0;font-size:1.02em}
nav.toc{font-size:.9em;margin:1em 0 2em} nav.toc ol{margin:.2em 0;padding-left:1.6em}
nav.toc>ol{columns:2;column-gap:3em} nav.toc li{break-inside:avoid}
nav.toc a{color:#1f6fb5;text-decoration:none} td.text,th.text{text-align:left}
table.wide{display:block;overflow-x:auto;max-width:100%}
details>summary{cursor:pointer;color:#1f6fb5;font-size:.9em;margin:.4em 0}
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


def panel_margins(fig: plt.Figure, *, left: float = 0.85, right: float = 0.2,
                  top: float = 0.35, bottom: float = 0.55, hspace: float = 0.45,
                  wspace: float = 0.75) -> None:
    """Fixed margins and gaps in inches for a grid of panels (``subplots_adjust``).

    ``tight_layout`` measures every tick label with a full draw before the real one: on a
    figure of a dozen panels that is half of its drawing time, and these grids' labels are
    alike from panel to panel, so margins that fit them are known beforehand."""
    w, h = fig.get_size_inches()
    gs = fig.axes[0].get_subplotspec().get_gridspec() if fig.axes else None
    nrow, ncol = gs.get_geometry() if gs is not None else (1, 1)
    panel_h = (h - top - bottom - hspace * (nrow - 1)) / nrow
    panel_w = (w - left - right - wspace * (ncol - 1)) / ncol
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h,
                        bottom=bottom / h, hspace=hspace / panel_h, wspace=wspace / panel_w)


def _render_job(job) -> bytes:
    make, args, dpi, tight = job
    return figure_png(make(*args), dpi, tight)


def free_cores(interval_s: float = 0.05) -> int:
    """Cores not busy now: ``cpu_count`` minus the cores the machine's other processes keep
    busy (:func:`busy_cores`, at least 1 left). On a machine that other jobs keep busy,
    worker processes only add their start-up and copy-on-write cost, so figures are then
    drawn here (as ``make -l`` does)."""
    n = os.cpu_count() or 1
    return max(1, min(n, n - int(busy_cores(interval_s) + 0.5)))


def busy_cores(interval_s: float = 0.05) -> float:
    """Cores in use over the next ``interval_s`` (Linux ``/proc/stat``), else the 1-minute
    load average. Not the load average where it can be avoided: it still counts, for about a
    minute, the workers of this command's previous stage (the FE runs, the identification),
    which are idle by the time the figures are drawn."""
    import time

    try:
        before = Path("/proc/stat").read_text()
        time.sleep(interval_s)
        after = Path("/proc/stat").read_text()
        return busy_from_stat(before, after, os.cpu_count() or 1)
    except (OSError, ValueError, IndexError):
        try:
            return os.getloadavg()[0]
        except OSError:
            return 0.0


def busy_from_stat(before: str, after: str, n_cpus: int) -> float:
    """Busy cores between two readings of ``/proc/stat`` (its first, all-CPU line: user nice
    system idle iowait irq softirq steal ... in clock ticks): n_cpus x the fraction of ticks
    not idle and not waiting for I/O (proc(5))."""
    def ticks(text):
        fields = [int(v) for v in text.splitlines()[0].split()[1:9]]
        return sum(fields), fields[3] + fields[4]

    total0, idle0 = ticks(before)
    total1, idle1 = ticks(after)
    elapsed = total1 - total0
    if elapsed <= 0:
        return 0.0
    return n_cpus * max(0.0, 1.0 - (idle1 - idle0) / elapsed)


def _one_thread_per_worker() -> None:
    """A drawing worker runs one BLAS thread: the workers are the parallelism, and idle BLAS
    threads spinning in every forked worker would only take CPU from them."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


class FigureRenderer:
    """Figures drawn in worker processes while the caller goes on (tables, files).

    ``submit(jobs)`` queues ``name -> (make, args, dpi, tight_bbox)`` jobs, ``make(*args)``
    returning a Figure (module-level functions; the arguments are pickled, so keep them to
    result objects); ``results(names)`` waits and returns ``name -> PNG bytes`` for
    ``names`` in their order (default: every job, in submission order). Agg drawing is
    CPU-bound and single-threaded, so forked processes (no re-import) shorten the wall time
    when cores are free (default: :func:`free_cores`); with one free core, ``workers=1`` or
    no ``fork``, jobs are drawn at ``results()``, one after the other (each once, however
    often it is asked for). Use as a context manager.
    """

    def __init__(self, workers: int | None = None):
        import multiprocessing as mp

        self.workers = workers or free_cores()
        self._jobs: dict[str, tuple] = {}
        self._futures: dict = {}
        self._done: dict = {}  # drawn here (no pool), so that results() draws each once
        self._pool = None
        if self.workers > 1 and "fork" in mp.get_all_start_methods():
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"),
                                             initializer=_one_thread_per_worker)

    def submit(self, jobs: Mapping[str, tuple]) -> None:
        for name, job in jobs.items():
            self._jobs[name] = job
            if self._pool is not None:
                self._futures[name] = self._pool.submit(_render_job, job)

    def results(self, names=None) -> dict[str, bytes]:
        """name -> PNG bytes of the jobs ``names`` (default every job submitted)."""
        names = list(self._jobs) if names is None else list(names)
        if self._pool is None:
            return {name: self._drawn(name) for name in names}
        return {name: self._futures[name].result() for name in names}

    def _drawn(self, name) -> bytes:
        if name not in self._done:
            self._done[name] = _render_job(self._jobs[name])
        return self._done[name]

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)


def render_figures(jobs: Mapping[str, tuple], workers: int | None = None) -> dict[str, bytes]:
    """PNG bytes of many figures, drawn in parallel (:class:`FigureRenderer`)."""
    with FigureRenderer(workers or min(len(jobs), free_cores())) as r:
        r.submit(jobs)
        return r.results()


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


def html_table(df: pd.DataFrame | Block, float_format: str | None = None,
               index: bool = False, na_rep: str = "") -> str:
    """An HTML table (escaped). A :class:`Block` (or a frame without ``float_format``) is
    written with its quantities' rules (:mod:`fe_update.report.numbers`): units in the
    headers, digits per quantity; with ``float_format`` every float uses that format."""
    block = df if isinstance(df, Block) else Block(df, index=index)
    frame = block.frame
    keys = list(frame.columns)
    quantities = {k: block.quantity(k) for k in keys}
    head = [f'<th class="text">{escape(frame.index.name or "")}</th>'] if block.index else []
    for k in keys:
        q = quantities[k]
        label = block.labels.get(k, numbers.label_of(k))
        shown = None if isinstance(q, (list, tuple)) else q
        cls = ' class="text"' if q is None else ""
        head.append(f"<th{cls}>{escape(numbers.header(label, shown))}</th>")
    rows = []
    for r, (name, values) in enumerate(frame.iterrows()):
        cells = [f'<td class="text">{escape(name)}</td>'] if block.index else []
        for k in keys:
            q = quantities[k]
            q = q[r] if isinstance(q, (list, tuple)) else q
            text = _cell_text(values[k], q, float_format, na_rep)
            cells.append(f'<td class="text">{escape(text)}</td>' if q is None
                         else f"<td>{escape(text)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    wide = ' class="wide"' if len(keys) > 12 else ""
    return (f"<table{wide}><thead><tr>{''.join(head)}</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


def _cell_text(v, q, float_format: str | None, na_rep: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return na_rep
    if float_format is not None and isinstance(v, float):
        return format(v, float_format)
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return numbers.format_value(v, q)


def paragraph(text: str, css_class: str | None = None) -> str:
    cls = f' class="{css_class}"' if css_class else ""
    return f"<p{cls}>{escape(text)}</p>"


def folded(summary: str, html_text: str, rows: int, at: int = 40) -> str:
    """``html_text`` (a table of ``rows`` rows) folded under a one-line ``summary`` that opens
    it when it has more than ``at`` rows (the xlsx has it whole either way)."""
    if rows <= at:
        return html_text
    return f"<details><summary>{escape(summary)}</summary>{html_text}</details>"


def bullet_list(items: Iterable[str]) -> str:
    return "<ul>" + "".join(f"<li>{escape(i)}</li>" for i in items) + "</ul>"


@dataclass(frozen=True)
class Section:
    """A titled part of a page: ``<h{level}>title</h{level}>`` then ``parts`` (HTML strings)
    and the ``subsections`` (one level deeper). ``anchor`` is its id (default: from the
    title), the target of the table of contents."""

    title: str
    parts: Sequence[str] = ()
    subsections: Sequence[Section] = ()
    level: int = 2
    anchor: str | None = None

    @property
    def id(self) -> str:
        return self.anchor or re.sub(r"[^a-z0-9]+", "-", self.title.lower()).strip("-")

    def render(self) -> list[str]:
        h = self.level
        out = [f'<h{h} id="{escape(self.id)}">{escape(self.title)}</h{h}>', *self.parts]
        for sub in self.subsections:
            out += Section(sub.title, sub.parts, sub.subsections, h + 1, sub.anchor).render()
        return out


def summary_html(sentences: Sequence[str]) -> str:
    """The summary box: plain sentences, one paragraph each."""
    return '<div class="summary">' + "".join(f"<p>{escape(t)}</p>" for t in sentences) + \
        "</div>"


def toc_html(sections: Sequence[Section]) -> str:
    """A table of contents of the sections (two levels)."""
    def items(secs):
        return "".join(f'<li><a href="#{escape(s.id)}">{escape(s.title)}</a>'
                       + (f"<ol>{items(s.subsections)}</ol>" if s.subsections else "")
                       + "</li>" for s in secs)

    return f'<nav class="toc"><b>Contents</b><ol>{items(sections)}</ol></nav>'


def page(title: str, body: Iterable[str | Section], heading: str | None = None,
         summary: Sequence[str] | None = None, toc: bool = False) -> str:
    """The self-contained report page: ``<title>``, the inline :data:`CSS`, an ``<h1>``
    (``heading``, default ``title``), the ``summary`` sentences, a table of contents of the
    body's sections (``toc``) and the body (HTML strings and sections, in order)."""
    body = list(body)
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             "<meta name='viewport' content='width=device-width, initial-scale=1'>",
             f"<title>{escape(title)}</title><style>{CSS}</style></head><body>",
             f"<h1>{escape(heading if heading is not None else title)}</h1>"]
    if summary:
        parts.append(summary_html(summary))
    if toc:
        parts.append(toc_html([b for b in body if isinstance(b, Section)]))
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
    """One table: a frame, the title written above it in a sheet, and how its numbers are
    written. ``quantities`` override :func:`~fe_update.report.numbers.quantity_of` per column
    key (a sequence: one quantity per row, for tables whose rows are different quantities;
    None: text); ``labels`` are the page's column names (the xlsx keeps the keys)."""

    frame: pd.DataFrame
    title: str | None = None
    index: bool = False
    quantities: Mapping = field(default_factory=dict)
    labels: Mapping[str, str] = field(default_factory=dict)

    def quantity(self, key):
        if key in self.quantities:
            return self.quantities[key]
        return numbers.quantity_of(key, self.frame[key].to_numpy())


def _number_formats(ws, block: Block, first_row: int) -> None:
    """Excel number formats per cell (the cell keeps the full-precision value)."""
    offset = 1 + (1 if block.index else 0)
    for j, key in enumerate(block.frame.columns):
        q = block.quantity(key)
        if q is None:
            continue
        values = block.frame[key].to_numpy()
        for r, v in enumerate(values):
            qr = q[r] if isinstance(q, (list, tuple)) else q
            fmt = numbers.excel_format(v, qr)
            if fmt is not None:
                ws.cell(row=first_row + r, column=offset + j).number_format = fmt


def _write_blocks(xl: pd.ExcelWriter, sheet: str, blocks: Sequence[Block]) -> None:
    """Blocks one below the other: title row, header row, data rows, one empty row."""
    row = 0
    for b in blocks:
        if b.title is not None:
            pd.DataFrame({"title": [b.title]}).to_excel(xl, sheet_name=sheet, index=False,
                                                        header=False, startrow=row)
            row += 1
        b.frame.to_excel(xl, sheet_name=sheet, index=b.index, startrow=row)
        _number_formats(xl.sheets[sheet], b, row + 2)
        row += len(b.frame) + 2


def write_xlsx(path: str | os.PathLike,
               sheets: Mapping[str, pd.DataFrame | Block | Sequence[Block]]) -> Path:
    """Write an Excel workbook (openpyxl): each sheet a DataFrame (no index), a :class:`Block`
    or several blocks stacked; numbers get their quantity's Excel number format."""
    path = Path(path)
    with pd.ExcelWriter(path, engine="openpyxl") as xl:
        for name, content in sheets.items():
            if isinstance(content, pd.DataFrame):
                content = [Block(content)]
            elif isinstance(content, Block):
                content = [content]
            _write_blocks(xl, name, content)
    return path
