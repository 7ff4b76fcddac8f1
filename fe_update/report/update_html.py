"""The model update's self-contained HTML report (the page shell, tables and embedded figures
come from :mod:`fe_update.report.kit`)."""

from __future__ import annotations

import os
from pathlib import Path

from fe_update.report import kit
from fe_update.report.kit import Section
from fe_update.report.update_xlsx import report_tables
from fe_update.updating.calibrate import CalibrationResult

_CAPTIONS = {
    "frequency_comparison": "Measured, initial and updated natural frequencies of the paired "
                            "modes, and the FE error.",
    "mac_matrix": "Modal assurance criterion between measured and FE modes.",
    "ga_convergence": "Genetic algorithm: best and mean surrogate objective per generation.",
    "response_surfaces": "Surrogate objective for each parameter pair (other parameters at the "
                         "optimum); the optimum is marked.",
    "mode_shapes": "Measured and updated FE mode shapes at the sensors, per girder line.",
}


def _table(df, index: bool = False) -> str:
    return kit.html_table(df, ".6g", index=index)


def _sections(res: CalibrationResult, pngs: dict[str, bytes]) -> list[Section]:
    t = report_tables(res)

    def fig(name: str) -> str:
        return kit.figure_html(name, pngs[name], _CAPTIONS.get(name, name))

    notes = "".join(kit.paragraph(n, "note") for n in res.calibration.notes)
    return [
        Section("Summary", [_table(t["summary"]), notes]),
        Section("Parameters", [_table(t["parameters"])]),
        Section("Frequencies", [_table(t["frequencies"]), fig("frequency_comparison")]),
        Section("Mode shapes and MAC", [fig("mode_shapes"), fig("mac_matrix")], [
            Section("MAC, updated model", [_table(t["mac"], index=True)]),
            Section("MAC, initial model", [_table(t["mac_initial"], index=True)])]),
        Section("Sequential response-surface rounds", [_table(t["rounds"])]),
        Section("Response surfaces", [fig("response_surfaces")], [
            Section("Surface statistics", [_table(t["rs_statistics"])]),
            Section("Coefficients (coded units)", [_table(t["rs_coefficients"])])]),
        Section("Genetic algorithm", [fig("ga_convergence")]),
        Section("Design points", [_table(t["design"])]),
    ]


def render_html(res: CalibrationResult, pngs: dict[str, bytes]) -> str:
    """The report as one HTML string."""
    return kit.page(f"FE model updating: {res.initial_model.name}", _sections(res, pngs))


def write_html(res: CalibrationResult, pngs: dict[str, bytes],
               path: str | os.PathLike) -> Path:
    return kit.write_text(path, render_html(res, pngs))
