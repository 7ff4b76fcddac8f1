"""Never a non-finite success: a result holding NaN or inf is refused before it is written.

A NaN or an infinity in a response history, a calibrated parameter or a DAF statistic means
the computation left the range where it means anything (an overflow, a division by a zero
mass, a diverging integration); writing it as a success would hand the user a report that
silently says "nan mm". :func:`require_finite` stops the command instead with one line that
says which quantity, where the first bad value is and why it happens (a
:class:`~fe_update.errors.ModelError`: exit code 2, nothing written).
"""

from __future__ import annotations

import numpy as np

from fe_update.errors import ModelError


def first_bad(values) -> tuple[int, ...] | None:
    """Index of the first NaN or inf of ``values`` (C order), None when all are finite."""
    a = np.asarray(values, dtype=float)
    bad = ~np.isfinite(a)
    if not bad.any():
        return None
    return tuple(int(i) for i in np.unravel_index(int(np.argmax(bad)), a.shape))


def require_finite(what: str, why: str, **quantities) -> None:
    """Raise :class:`ModelError` when one of ``quantities`` (name -> array) holds NaN or inf.

    ``what`` names the result (e.g. "x.toml: the passage"), ``why`` says what usually causes
    it and what to change. The message names the quantity, the count of bad values and the
    index of the first one.
    """
    for name, values in quantities.items():
        a = np.asarray(values, dtype=float)
        index = first_bad(a)
        if index is None:
            continue
        n_bad = int(np.count_nonzero(~np.isfinite(a)))
        at = f" (first at index {index})" if a.ndim else ""
        raise ModelError(f"{what}: {name} holds {n_bad} of {a.size} values that are NaN or "
                         f"infinite{at}; nothing was written: {why}")
