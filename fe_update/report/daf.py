"""DAF study report: ``report.xlsx``, PNG figures and a self-contained ``report.html``.

Top layer only (files and plots). A study hands over a complete :class:`StudyResult`; this
module renders its panels (contours, curves with mean +- std, shaded mean +- std histories and
DAF histograms) with the code values drawn beside the computed DAF, and writes everything into
a temporary folder that is renamed onto ``out_dir`` at the end (nothing half-written).
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from fe_update.daf.codes import CODE_SOURCES
from fe_update.daf.result import BandPanel, ContourPanel, CurvePanel, HistogramPanel, StudyResult
from fe_update.daf.statistics import DAF_PERCENTILE

_CODE_STYLE = {"AASHTO LRFD": ("tab:red", "--"), "OHBDC 1983": ("tab:purple", "-."),
               "IRC:6 RC": ("tab:green", ":"), "IRC:6 steel": ("tab:olive", ":")}


def _figure_contour(p: ContourPanel):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    z = np.asarray(p.z, float)
    cs = ax.contourf(p.x, p.y, z, levels=14, cmap="viridis")
    lines = ax.contour(p.x, p.y, z, levels=7, colors="k", linewidths=0.5)
    ax.clabel(lines, fmt="%.3f", fontsize=7)
    fig.colorbar(cs, ax=ax, label=p.z_label)
    ax.set_xlabel(p.x_label)
    ax.set_ylabel(p.y_label)
    ax.set_title(p.title, fontsize=10)
    return fig


def _figure_curves(p: CurvePanel):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for label, (x, mean, std) in p.series.items():
        x, mean, std = (np.asarray(v, float) for v in (x, mean, std))
        (line,) = ax.plot(x, mean, marker="o", ms=3, label=f"{label} (mean)")
        ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.2)
    for label, (x, y) in p.code_curves.items():
        color, style = _CODE_STYLE.get(label, ("grey", "--"))
        ax.plot(np.asarray(x, float), np.asarray(y, float), color=color, ls=style, lw=1.5,
                label=label)
    ax.set_xlabel(p.x_label)
    ax.set_ylabel(p.y_label)
    ax.set_title(p.title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


def _figure_bands(p: BandPanel):
    fig, ax = plt.subplots(figsize=(6.8, 4.0))
    for label, (t, mean, std) in p.series.items():
        t, mean, std = (np.asarray(v, float) for v in (t, mean, std))
        (line,) = ax.plot(t, mean, lw=1.2, label=f"{label} mean")
        ax.fill_between(t, mean - std, mean + std, color=line.get_color(), alpha=0.25,
                        label=f"{label} mean ± std")
    ax.set_xlabel(p.x_label)
    ax.set_ylabel(p.y_label)
    ax.set_title(p.title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def _figure_histogram(p: HistogramPanel):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, s in p.samples.items():
        s = np.asarray(s, float)
        ax.hist(s, bins=max(5, min(40, s.size // 5)), alpha=0.5, label=label)
        ax.axvline(np.percentile(s, DAF_PERCENTILE), color="k", lw=0.8, ls="--")
    for label, value in p.code_values.items():
        color, style = _CODE_STYLE.get(label, ("grey", "--"))
        ax.axvline(value, color=color, ls=style, lw=1.5, label=f"{label} {value:.3f}")
    ax.set_xlabel("DAF")
    ax.set_ylabel("samples")
    ax.set_title(p.title, fontsize=10)
    ax.legend(fontsize=7)
    return fig


_RENDER = {ContourPanel: _figure_contour, CurvePanel: _figure_curves, BandPanel: _figure_bands,
           HistogramPanel: _figure_histogram}


def render_png(panel) -> bytes:
    """PNG bytes of one panel (dpi 110)."""
    fig = _RENDER[type(panel)](panel)
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


_CSS = """body{font-family:Segoe UI,Helvetica,Arial,sans-serif;margin:2em;max-width:1100px;
color:#222}h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}td,th{border:1px solid #bbb;
padding:2px 6px;text-align:right}th{background:#eee}img{max-width:100%;margin:0.5em 0}
.def{background:#f6f6f6;padding:0.6em;border-left:3px solid #888}"""


def _html_table(df: pd.DataFrame) -> str:
    return df.to_html(index=False, float_format=lambda v: f"{v:.4g}", border=0)


def build_html(result: StudyResult, images: dict[str, bytes]) -> str:
    """The self-contained HTML report (inline CSS, base64 PNGs)."""
    parts = [(f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
             f"{html.escape(result.title)}</title><style>{_CSS}</style></head><body>"),
             f"<h1>{html.escape(result.title)}</h1>",
             (f"<p>Study type <b>{html.escape(result.study_type)}</b>; run time "
             f"{result.elapsed_s:.1f} s.</p>"),
             f"<h2>DAF definition</h2><p class='def'>{html.escape(result.definition)}</p>",
             "<h2>Parameters</h2>",
             _html_table(pd.DataFrame({"parameter": list(result.parameters),
                                       "value": [str(v) for v in result.parameters.values()]}))]
    if result.notes:
        parts.append("<h2>Notes</h2><ul>" + "".join(
            f"<li>{html.escape(n)}</li>" for n in result.notes) + "</ul>")
    if not result.acceptance.empty:
        parts += ["<h2>Seed trends vs this run</h2>", _html_table(result.acceptance)]
    parts.append("<h2>Figures</h2>")
    for name, png in images.items():
        b64 = base64.b64encode(png).decode("ascii")
        parts.append(f"<img alt='{html.escape(name)}' src='data:image/png;base64,{b64}'>")
    parts += ["<h2>Results</h2>", _html_table(result.table),
              "<h2>Code values (formula and source)</h2>",
              _html_table(pd.DataFrame({"code": list(CODE_SOURCES),
                                        "formula and source": list(CODE_SOURCES.values())})),
              "</body></html>"]
    return "\n".join(parts)


def _write_xlsx(path: Path, result: StudyResult) -> None:
    with pd.ExcelWriter(path, engine="openpyxl") as xl:
        result.table.to_excel(xl, sheet_name="results", index=False)
        pd.DataFrame({"parameter": ["study_type", "title", "definition", *result.parameters],
                      "value": [result.study_type, result.title, result.definition,
                                *(str(v) for v in result.parameters.values())]}
                     ).to_excel(xl, sheet_name="parameters", index=False)
        pd.DataFrame({"code": list(CODE_SOURCES), "formula": list(CODE_SOURCES.values())}
                     ).to_excel(xl, sheet_name="codes", index=False)
        if not result.acceptance.empty:
            result.acceptance.to_excel(xl, sheet_name="acceptance", index=False)
        if result.notes:
            pd.DataFrame({"note": list(result.notes)}).to_excel(xl, sheet_name="notes",
                                                                 index=False)


def write_report(result: StudyResult, out_dir, inputs=()) -> Path:
    """Write ``report.xlsx``, ``<panel>.png`` and ``report.html`` atomically into out_dir.

    Everything goes to a temporary sibling folder first; an existing ``out_dir`` is replaced
    only after the new one is complete.
    """
    from fe_update.outputs import staged_folder

    out = Path(out_dir).resolve()
    with staged_folder(out, inputs) as tmp:
        images = {p.name: render_png(p) for p in result.panels}
        for name, png in images.items():
            (tmp / f"{name}.png").write_bytes(png)
        _write_xlsx(tmp / "report.xlsx", result)
        (tmp / "report.html").write_text(build_html(result, images), encoding="utf-8")
    return out
