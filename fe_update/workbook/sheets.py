"""Raw sheet access: read cells with pandas (openpyxl or calamine) and locate every problem.

A :class:`Sheet` holds the cells of one worksheet as an object array whose row ``i`` is Excel
row ``i + 1`` and column ``j`` is Excel column ``j + 1`` (pandas is called with
``header=None, dtype=object, na_filter=False`` so nothing is guessed or dropped). Names of
sheets and columns are compared after :func:`norm` (strip, lower-case), as the contract says.
Every error message starts with ``<file>: sheet '<name>', row <n>, column '<col>':``.
"""

from __future__ import annotations

import datetime as _dt
import math
import numbers
import os
from dataclasses import dataclass
from typing import Self

import numpy as np
import pandas as pd

from fe_update.errors import InputError

ENGINES = ("auto", "openpyxl", "calamine")
_MINUS_SIGNS = str.maketrans({"\u2212": "-", "\u2013": "-"})


def norm(name) -> str:
    """Name as compared by the contract: surrounding spaces ignored, case-insensitive."""
    return _cell_text(name).lower()


def column_letter(index: int) -> str:
    """Excel letter of a 0-based column index (0 -> 'A', 26 -> 'AA')."""
    letters = ""
    index += 1
    while index:
        index, rem = divmod(index - 1, 26)
        letters = chr(ord("A") + rem) + letters
    return letters


def _cell_text(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    if isinstance(value, _dt.datetime) and value.time() == _dt.time(0):
        return value.date().isoformat()
    if isinstance(value, (_dt.date, _dt.time)):
        return value.isoformat()
    return str(value).strip()


def is_empty(value) -> bool:
    """True for a blank cell (``""``/None) or an Excel error value (pandas gives NaN)."""
    return _cell_text(value) == ""


def show(value) -> str:
    """A cell value quoted for a message: ``'abc'``, ``-3.5``, ``'2024-05-01'``."""
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, numbers.Real):
        return format(float(value), ".15g")  # same text whichever engine gave int or float
    return repr(_cell_text(value) if not isinstance(value, str) else value)


def empty_reason(value) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "cell is empty or holds an Excel error value (#N/A, #DIV/0!, ...)"
    return "cell is empty"


def cell_float(value) -> float | str:
    """Cell -> finite float, or the reason it is not one (a string to put in a message)."""
    if isinstance(value, bool):
        return f"{show(value)} is not a number"
    if isinstance(value, numbers.Real):
        out = float(value)
        return out if math.isfinite(out) else f"{show(value)} is not a finite number"
    if isinstance(value, (_dt.date, _dt.time)):
        return f"{show(value)} is a date/time, not a number"
    if isinstance(value, str):
        text = value.strip().translate(_MINUS_SIGNS)
        try:
            out = float(text)
        except ValueError:
            hint = ""
            if "," in text:
                try:
                    float(text.replace(",", "."))
                    hint = " (decimal comma? use a point)"
                except ValueError:
                    pass
            return f"{show(value)} is not a number{hint}"
        return out if math.isfinite(out) else f"{show(value)} is not a finite number"
    return f"{show(value)} is not a number"


@dataclass(frozen=True, eq=False)
class Sheet:
    """Cells of one worksheet; ``cells[i, j]`` is Excel row ``i + 1``, column ``j + 1``."""

    path: str
    name: str
    cells: np.ndarray

    @property
    def n_rows(self) -> int:
        return int(self.cells.shape[0])

    def where(self, row: int | None = None, column: str | None = None) -> str:
        """Location prefix; ``row`` is 0-based (Excel row ``row + 1``). A sheet without a
        name is a file of its own (a CSV table): its path alone."""
        text = f"{self.path}: sheet {self.name!r}" if self.name else str(self.path)
        if row is not None:
            text += f", row {row + 1}"
        if column is not None:
            text += f", column {column!r}"
        return text

    def error(self, row: int | None, column: str | None, what: str) -> InputError:
        return InputError(f"{self.where(row, column)}: {what}")

    def has_data(self) -> bool:
        return any(not is_empty(v) for v in self.cells.ravel())


@dataclass(frozen=True, eq=False)
class Table:
    """A sheet with a header in row 1: normalised column name -> index, and data rows.

    ``rows`` are 0-based row indices of the data rows below the header; ``headers`` maps a
    column index to its header text as written (stripped).
    """

    sheet: Sheet
    columns: dict[str, int]
    headers: dict[int, str]
    rows: tuple[int, ...]

    def has(self, name: str) -> bool:
        return name.lower() in self.columns

    def index(self, name: str) -> int:
        return self.columns[name.lower()]

    def header(self, name: str) -> str:
        return self.headers[self.index(name)]

    def value(self, row: int, name: str):
        return self.sheet.cells[row, self.index(name)]

    def error(self, row: int | None, name: str | None, what: str) -> InputError:
        col = self.header(name) if name is not None and self.has(name) else name
        return self.sheet.error(row, col, what)

    def text(self, row: int, name: str, expected: str = "a value") -> str:
        value = self.value(row, name)
        if is_empty(value):
            raise self.error(row, name, f"{empty_reason(value)}; expected {expected}")
        return _cell_text(value)

    def number(self, row: int, name: str, expected: str = "a number") -> float:
        value = self.value(row, name)
        if is_empty(value):
            raise self.error(row, name, f"{empty_reason(value)}; expected {expected}")
        out = cell_float(value)
        if isinstance(out, str):
            raise self.error(row, name, f"{out}; expected {expected}")
        return out

    def positive(self, row: int, name: str, unit: str) -> float:
        out = self.number(row, name, f"a number > 0 ({unit})")
        if out <= 0:
            raise self.error(row, name, f"{show(self.value(row, name))} must be > 0 ({unit})")
        return out

    def integer(self, row: int, name: str, expected: str = "a whole number") -> int:
        out = self.number(row, name, expected)
        if not out.is_integer():
            raise self.error(row, name, f"{show(self.value(row, name))} is not {expected}")
        return int(out)


def read_table(
    sheet: Sheet,
    required: tuple[str, ...],
    optional: tuple[str, ...] = (),
    keep_blank_rows: bool = False,
) -> Table:
    """Parse the header (Excel row 1) and the data rows of a sheet.

    Columns not in ``required``/``optional`` are kept (record and modes sheets use them for
    sensor ids; other sheets ignore them). Wholly blank rows are skipped unless
    ``keep_blank_rows`` (records: a blank row is a missing sample); trailing blank rows are
    always dropped.
    """
    expected = ", ".join(required + optional)
    if sheet.n_rows == 0:
        raise sheet.error(
            None, None, f"the sheet is empty; expected a header row (row 1) with columns {expected}"
        )
    columns: dict[str, int] = {}
    headers: dict[int, str] = {}
    body = sheet.cells[1:]
    for j, raw in enumerate(sheet.cells[0]):
        text = _cell_text(raw)
        if not text:
            filled = [i for i in range(body.shape[0]) if not is_empty(body[i, j])]
            if filled:
                raise sheet.error(
                    0,
                    None,
                    f"column {column_letter(j)} has no header but holds data (row "
                    f"{filled[0] + 2}: {show(body[filled[0], j])}); give it a column name",
                )
            continue
        key = text.lower()
        if key in columns:
            raise sheet.error(
                0,
                text,
                f"column name appears twice (columns {column_letter(columns[key])} and "
                f"{column_letter(j)}; names are case-insensitive)",
            )
        columns[key] = j
        headers[j] = text
    for name in required:
        if name.lower() not in columns:
            found = ", ".join(headers.values()) or "none"
            raise sheet.error(
                0, name, f"column is missing; expected columns {expected} (found: {found})"
            )
    last = body.shape[0]
    while last and _blank_row(body[last - 1]):
        last -= 1
    if keep_blank_rows:  # records: a blank row inside is a missing sample, reported later
        rows = tuple(range(1, last + 1))
    else:
        rows = tuple(i + 1 for i in range(last) if not _blank_row(body[i]))
    return Table(sheet=sheet, columns=columns, headers=headers, rows=rows)


def _blank_row(row: np.ndarray) -> bool:
    return all(is_empty(v) for v in row)


def float_block(table: Table, column_indices: list[int], on_empty: str) -> np.ndarray:
    """Cells of the data rows x the given columns as float64, shape ``(n_rows, n_cols)``.

    Fast path: one ``astype(float)`` over the object block. If that fails or lets through
    something that is not a plain number, the block is scanned cell by cell in Excel reading
    order and the first bad cell is reported with its row and column; an empty cell gives
    ``"<cell is empty>; <on_empty>"``.
    """
    sheet = table.sheet
    rows = np.asarray(table.rows, dtype=np.intp)
    block = sheet.cells[np.ix_(rows, np.asarray(column_indices, dtype=np.intp))]
    kinds = set(map(type, block.ravel()))
    if kinds <= {int, float, np.float64, np.int64}:
        out = block.astype(np.float64)
        if np.isfinite(out).all():
            return out
    out = np.empty(block.shape, dtype=np.float64)
    for i, j in np.ndindex(block.shape):
        value = block[i, j]
        name = table.headers[column_indices[j]]
        if is_empty(value):
            raise sheet.error(int(rows[i]), name, f"{empty_reason(value)}; {on_empty}")
        converted = cell_float(value)
        if isinstance(converted, str):
            raise sheet.error(int(rows[i]), name, converted)
        out[i, j] = converted
    return out


class Book:
    """An open workbook; reads every sheet with one engine.

    ``engine="auto"`` is calamine (Rust; about 12x faster than openpyxl on a 12 x 30,000
    record, see ``benchmarks/read_workbook.py``), which returns the same values as openpyxl
    (``tests/workbook/test_reader.py`` checks this). calamine is used for the small sheets too:
    openpyxl's read-only mode parses every worksheet on opening when a file has no
    ``<dimension>`` element (as files written by openpyxl's write-only mode), so mixing the two
    would cost the full openpyxl time. Neither engine is reached before
    :func:`~fe_update.workbook.container.check_xlsx_container` has refused DTDs and zip bombs.
    The file is only read, never written.
    """

    def __init__(self, path: str | os.PathLike, engine: str = "auto"):
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        self.path = str(path)
        self._file = os.fspath(path)
        self.engine = engine
        self._open: dict[str, pd.ExcelFile] = {}
        self._sheets: dict[str, Sheet] = {}
        try:
            self.sheet_names: tuple[str, ...] = tuple(self._excel(self._engine).sheet_names)
            self._by_norm = self._index_names()
        except BaseException:
            self.close()
            raise

    def _index_names(self) -> dict[str, str]:
        by_norm: dict[str, str] = {}
        for name in self.sheet_names:
            key = norm(name)
            if key in by_norm:
                raise InputError(
                    f"{self.path}: sheets {by_norm[key]!r} and {name!r} have the same name "
                    "(sheet names are case-insensitive); rename one"
                )
            by_norm[key] = name
        return by_norm

    @property
    def _engine(self) -> str:
        return "calamine" if self.engine == "auto" else self.engine

    def _excel(self, engine: str) -> pd.ExcelFile:
        if engine not in self._open:
            try:
                self._open[engine] = pd.ExcelFile(self._file, engine=engine)
            except InputError:
                raise
            except Exception as exc:  # noqa: BLE001 - parsers raise many types; report one line
                raise InputError(
                    f"{self.path}: cannot be read as an Excel workbook ({type(exc).__name__}: "
                    f"{exc})"
                ) from None
        return self._open[engine]

    def find(self, name: str) -> str | None:
        """Sheet name as written in the workbook for a contract name, or None."""
        return self._by_norm.get(norm(name))

    def read(self, name: str) -> Sheet:
        """Cells of sheet ``name`` (as written in the workbook); each sheet is read once."""
        if name not in self._sheets:
            self._sheets[name] = self._read(name, self._engine)
        return self._sheets[name]

    def _read(self, name: str, engine: str) -> Sheet:
        try:
            frame = pd.read_excel(
                self._excel(engine),
                sheet_name=name,
                header=None,
                dtype=object,
                na_filter=False,
            )
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 - parsers raise many types; report one line
            raise InputError(
                f"{self.path}: sheet {name!r} cannot be read ({type(exc).__name__}: {exc})"
            ) from None
        return Sheet(path=self.path, name=name, cells=frame.to_numpy(dtype=object))

    def close(self) -> None:
        for excel in self._open.values():
            excel.close()
        self._open.clear()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
