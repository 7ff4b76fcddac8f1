"""Load and save bridge model files (TOML). Only the CLI layer calls these."""

from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path

import tomli_w
from pydantic import ValidationError

from fe_update.errors import InputError
from fe_update.model.schema import BridgeModel


def _format_loc(loc) -> str:
    """``("geometry", "spans_m", 0)`` -> ``"geometry.spans_m[0]"``."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif not str(part).startswith("function-after"):
            text += f".{part}" if text else str(part)
    return text


def _first_error_line(path: str, exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = _format_loc(err["loc"])
    kind = err["type"]
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
        return f"{path}: {msg}"
    if kind == "missing":
        return f"{path}: required key {loc!r} is missing"
    if kind == "extra_forbidden":
        return f"{path}: unknown key {loc!r} (value {err.get('input')!r}); check its spelling"
    got = err.get("input")
    if isinstance(got, bool):
        return (f"{path}: key {loc!r}: {str(got).lower()} is a boolean; expected "
                f"{_EXPECTED.get(kind, 'a number')}")
    if kind == "finite_number":
        return f"{path}: key {loc!r}: {got!r} is not a finite number; expected a finite value"
    return f"{path}: key {loc!r}: {got!r} is invalid: {msg}"


#: what a strict type expects, in TOML words
_EXPECTED = {"int_type": "an integer", "float_type": "a number", "string_type": "a string",
             "list_type": "an array", "model_type": "a table"}


def parse_model(data: dict, source: str = "<model>") -> BridgeModel:
    """Validate a model dictionary (as read from TOML) into a :class:`BridgeModel`."""
    try:
        return BridgeModel.model_validate(data)
    except ValidationError as exc:
        raise InputError(_first_error_line(source, exc)) from None


def load_model(path: str | os.PathLike) -> BridgeModel:
    """Read and validate a bridge model TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: model file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; expected a model file (TOML)") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at "
                         f"offset {exc.start}); save the model file as UTF-8") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the model file ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    return parse_model(data, str(path))


def model_to_dict(model: BridgeModel) -> dict:
    """The model as a TOML-ready dictionary (optional sections left out when absent)."""
    return model.model_dump(exclude_none=True)


def dumps_model(model: BridgeModel) -> str:
    return tomli_w.dumps(model_to_dict(model))


def save_model(model: BridgeModel, path: str | os.PathLike) -> None:
    """Write ``model`` as TOML atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(dumps_model(model))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
