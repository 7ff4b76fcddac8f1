"""Self-contained HTML report: inline CSS, tables in HTML, figures as base64 PNG data URIs.
No external resources (no scripts, fonts, stylesheets or remote images)."""

from __future__ import annotations

import base64
import html
import os
from pathlib import Path

import pandas as pd

from fe_update.report.update_xlsx import report_tables
from fe_update.updating.calibrate import CalibrationResult

_CSS = """
body{font-family:Helvetica,Arial,sans-serif;margin:2em auto;max-width:1100px;color:#222}
h1{font-size:1.6em;border-bottom:2px solid #1f6fb5;padding-bottom:.2em}
h2{font-size:1.2em;margin-top:1.6em;color:#1f6fb5}
table{border-collapse:collapse;font-size:.8em;margin:.6em 0}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#eef3f8} td:first-child,th:first-child{text-align:left}
figure{margin:1em 0} figcaption{font-size:.85em;color:#555}
img{max-width:100%} .note{font-size:.85em;color:#7a4b00}
"""

_CAPTIONS = {
    "frequency_comparison": "Measured, initial and updated natural frequencies of the paired "
                            "modes, and the FE error.",
    "mac_matrix": "Modal assurance criterion between measured and FE modes.",
    "ga_convergence": "Genetic algorithm: best and mean surrogate objective per generation.",
    "response_surfaces": "Surrogate objective for each parameter pair (other parameters at the "
                         "optimum); the optimum is marked.",
    "mode_shapes": "Measured and updated FE mode shapes at the sensors, per girder line.",
}


def _table(df: pd.DataFrame, index: bool = False) -> str:
    return df.to_html(index=index, float_format=lambda v: f"{v:.6g}", border=0,
                      na_rep="nan", escape=True)


def _figure(name: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    cap = html.escape(_CAPTIONS.get(name, name))
    return (f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{cap}</figcaption></figure>")


def render_html(res: CalibrationResult, pngs: dict[str, bytes]) -> str:
    """The report as one HTML string."""
    t = report_tables(res)
    c = res.calibration
    notes = "".join(f'<p class="note">{html.escape(n)}</p>' for n in c.notes)
    title = html.escape(f"FE model updating: {res.initial_model.name}")
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{title}</title><style>{_CSS}</style></head><body>",
        f"<h1>{title}</h1>",
        "<h2>Summary</h2>", _table(t["summary"]), notes,
        "<h2>Parameters</h2>", _table(t["parameters"]),
        "<h2>Frequencies</h2>", _table(t["frequencies"]),
        _figure("frequency_comparison", pngs["frequency_comparison"]),
        "<h2>Mode shapes and MAC</h2>",
        _figure("mode_shapes", pngs["mode_shapes"]),
        _figure("mac_matrix", pngs["mac_matrix"]),
        "<h3>MAC, updated model</h3>", _table(t["mac"], index=True),
        "<h3>MAC, initial model</h3>", _table(t["mac_initial"], index=True),
        "<h2>Sequential response-surface rounds</h2>", _table(t["rounds"]),
        "<h2>Response surfaces</h2>",
        _figure("response_surfaces", pngs["response_surfaces"]),
        "<h3>Surface statistics</h3>", _table(t["rs_statistics"]),
        "<h3>Coefficients (coded units)</h3>", _table(t["rs_coefficients"]),
        "<h2>Genetic algorithm</h2>",
        _figure("ga_convergence", pngs["ga_convergence"]),
        "<h2>Design points</h2>", _table(t["design"]),
        "</body></html>",
    ]
    return "\n".join(parts)


def write_html(res: CalibrationResult, pngs: dict[str, bytes],
               path: str | os.PathLike) -> Path:
    path = Path(path)
    path.write_text(render_html(res, pngs), encoding="utf-8")
    return path
