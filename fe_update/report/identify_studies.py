"""Report of the identification studies (:mod:`fe_update.identify.studies`): one plot per
study and ``studies.xlsx`` (one sheet per study), written into the folder it is given."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from fe_update.identify.studies import STUDIES
from fe_update.report import kit


def plot_study(name: str, table: pd.DataFrame) -> plt.Figure:
    """Absolute error of each parameter (and the mean) versus the varied setting, one panel
    per method (the default smc beside the thesis's bootstrap filter), same axes."""
    field, _, label = STUDIES[name]
    cols = [c for c in table.columns if c.endswith("_err_pct")]
    methods = list(dict.fromkeys(table["method"]))
    fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods) + 1.2, 3.6),
                             sharey=True, squeeze=False)
    for ax, method in zip(axes[0], methods):
        part = table[table["method"] == method]
        pos = np.arange(len(part))
        for c in cols:
            ax.plot(pos, part[c].abs(), "o-", lw=1, ms=4, label=c[:-8])
        ax.plot(pos, part["mean_abs_err_pct"], "k-", lw=2.5, label="mean")
        ax.set_xticks(pos, [f"{v:g}" for v in part[field]])
        kit.finish_axes(ax, label, "|error| vs truth (%)" if ax is axes[0][0] else "",
                        f"{name}: {method}")
    axes[0][-1].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig


def write_studies(tables: dict[str, pd.DataFrame], folder: str | Path) -> Path:
    """Fill ``folder`` with ``study_<name>.png`` per study and ``studies.xlsx``."""
    folder = Path(folder)
    kit.write_pngs({f"study_{n}": kit.figure_png(plot_study(n, t)) for n, t in tables.items()},
                   folder)
    kit.write_xlsx(folder / "studies.xlsx", tables)
    return folder
