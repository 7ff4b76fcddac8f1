"""The report kit: page shell, tables, figure embedding, xlsx blocks, the backend chosen once."""

import ast
import base64
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from fe_update.report import kit

ROOT = Path(__file__).resolve().parents[2]
ENGINE = "openpyxl"


def test_page_is_one_self_contained_file():
    """The shell carries the CSS inline and the figure as a PNG data URI that decodes to the
    bytes given (reference: the PNG signature and the input bytes); headings nest."""
    fig = Figure(figsize=(2, 1))
    fig.add_subplot().plot([0, 1], [1, 0])
    png = kit.figure_png(fig, dpi=50)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    text = kit.page("T <1>", [kit.Section("A & B", [kit.figure_html("f", png, "cap")],
                                          [kit.Section("inner", ["<p>x</p>"])])],
                    summary=["One sentence."], toc=True)
    assert "<title>T &lt;1&gt;</title>" in text and '<h2 id="a-b">A &amp; B</h2>' in text
    assert '<h3 id="inner">inner</h3>' in text and kit.CSS in text
    assert text.index("One sentence.") < text.index("Contents") < text.index("<h2")
    assert '<a href="#a-b">' in text and '<a href="#inner">' in text
    src = re.search(r'src="data:image/png;base64,([^"]+)"', text).group(1)
    assert base64.b64decode(src) == png
    assert "<script" not in text and "<link" not in text and "http" not in text


def test_xlsx_blocks_read_back_in_place(tmp_path):
    """Two titled blocks on one sheet: title row, header, data, one blank row, next title
    (reference: the frames written, read back with openpyxl at the documented rows)."""
    a = pd.DataFrame(np.arange(6.0).reshape(3, 2) + 0.25, index=list("xyz"), columns=["c1", "c2"])
    b = pd.DataFrame({"c1": [10.5, 11.5]}, index=["u", "v"])
    path = kit.write_xlsx(tmp_path / "t.xlsx", {"plain": pd.DataFrame({"k": [1, 2]}),
                                                "two": [kit.Block(a, "first", index=True),
                                                        kit.Block(b, "second", index=True)]})
    first = pd.read_excel(path, sheet_name="two", header=1, index_col=0, nrows=3, engine=ENGINE)
    pd.testing.assert_frame_equal(first, a)
    raw = pd.read_excel(path, sheet_name="two", header=None, engine=ENGINE)
    assert raw.iloc[0, 0] == "first" and raw.iloc[len(a) + 3, 0] == "second"
    second = pd.read_excel(path, sheet_name="two", header=len(a) + 4, index_col=0, usecols="A:B",
                           engine=ENGINE)
    pd.testing.assert_frame_equal(second, b)
    assert pd.read_excel(path, sheet_name="plain", engine=ENGINE)["k"].tolist() == [1, 2]


def _python_files(*folders):
    for folder in folders:
        yield from (ROOT / folder).rglob("*.py")


def _imports_matplotlib(path: Path) -> bool:
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        if any(n.split(".")[0] == "matplotlib" for n in names):
            return True
    return False


def test_backend_chosen_once_and_plots_only_in_the_report_layer():
    """Only fe_update/report/__init__.py calls matplotlib.use; outside fe_update/report no
    package module imports matplotlib (reference: the source files themselves)."""
    callers = [p.relative_to(ROOT).as_posix() for p in _python_files("fe_update", "tools")
               if "matplotlib.use(" in p.read_text(encoding="utf-8")]
    assert callers == ["fe_update/report/__init__.py"]
    plotting = [p.relative_to(ROOT).as_posix() for p in _python_files("fe_update")
                if "report" not in p.relative_to(ROOT).parts and _imports_matplotlib(p)]
    assert plotting == []


def _line_figure(n):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot(np.arange(n), np.arange(n) ** 2)
    return fig


def test_figures_drawn_in_workers_equal_those_drawn_here():
    """Reference: the same figures drawn in this process, one after the other (Agg output is
    deterministic); names keep their order."""
    jobs = {f"f{n}": (_line_figure, (n,), 50, False) for n in (3, 5, 8)}
    with kit.FigureRenderer(workers=2) as r:
        r.submit(jobs)
        parallel = r.results()
    assert list(parallel) == ["f3", "f5", "f8"]
    assert parallel == kit.render_figures(jobs, workers=1)


def test_renderer_gives_the_figures_asked_for_each_drawn_once(monkeypatch):
    """Reference: counting. A renderer shared by two writers (the main job's) returns to each
    only the figures it names, in its order; without a pool each figure is drawn once even
    when two writers ask for it."""
    drawn = []
    real = kit._render_job
    monkeypatch.setattr(kit, "_render_job", lambda job: drawn.append(job[1]) or real(job))
    jobs = {f"f{n}": (_line_figure, (n,), 50, False) for n in (3, 5, 8)}
    with kit.FigureRenderer(workers=1) as r:
        r.submit(jobs)
        assert list(r.results(["f8", "f3"])) == ["f8", "f3"]
        assert list(r.results()) == ["f3", "f5", "f8"]
    assert sorted(drawn) == [(3,), (5,), (8,)]


def test_busy_cores_from_two_readings_of_proc_stat(monkeypatch):
    """Reference: proc(5) arithmetic by hand. Between the readings 400 ticks passed on 4
    CPUs, 250 of them idle or waiting for I/O: 4 x 150 / 400 = 1.5 cores busy, so 2 of the
    4 are free (1.5 rounds to 2); a reading with no ticks in between counts none busy."""
    before = "cpu  100 0 50 800 50 0 0 0 0 0\ncpu0 1 2 3\n"
    after = "cpu  180 10 110 1000 100 0 0 0 0 0\ncpu0 4 5 6\n"
    assert kit.busy_from_stat(before, after, 4) == pytest.approx(1.5)
    assert kit.busy_from_stat(before, before, 4) == 0.0
    monkeypatch.setattr(kit, "busy_cores", lambda interval_s=0.05: 1.5)
    monkeypatch.setattr(kit.os, "cpu_count", lambda: 4)
    assert kit.free_cores() == 2
    monkeypatch.setattr(kit, "busy_cores", lambda interval_s=0.05: 9.0)
    assert kit.free_cores() == 1


def test_long_tables_fold_under_one_line():
    """A table of more than 40 rows opens from a one-line summary; a short one is shown as
    it is (reference: the rows counted by hand)."""
    long_table = kit.html_table(pd.DataFrame({"k": range(41)}))
    folded = kit.folded("41 rows: show", long_table, 41)
    assert folded.startswith("<details><summary>41 rows: show</summary><table")
    assert folded.endswith("</table></details>") and long_table in folded
    short = kit.html_table(pd.DataFrame({"k": range(40)}))
    assert kit.folded("40 rows", short, 40) == short
