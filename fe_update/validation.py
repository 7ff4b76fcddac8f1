"""The validation layer every input file goes through: strict pydantic models, one-line errors.

Every TOML input (bridge model, scenario, study, vehicle file) is read by :func:`load_toml` and
validated into a :class:`Strict` model. Numbers are strict: a bool or a string is not a number
(TOML ``girder_count = true`` or ``E_Pa = "3e10"`` is refused), and a non-finite number (TOML
``inf``, ``nan``) is refused everywhere. A validation failure becomes ONE line
(:func:`error_line`) naming the file, the key (dotted, list items as ``[i]``), the value
received and what was expected, with a spelling hint for an unknown key.
"""

from __future__ import annotations

import difflib
import os
import tomllib
import types
import typing
from pathlib import Path
from typing import Annotated, Literal, get_args, get_origin

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    TypeAdapter,
    ValidationError,
    create_model,
)
from pydantic.fields import FieldInfo

from fe_update.errors import InputError

#: numbers: ints are accepted as floats, bools and strings are not; finiteness from the config
Number = Annotated[float, Strict()]
Pos = Annotated[float, Strict(), Field(gt=0)]
NonNeg = Annotated[float, Strict(), Field(ge=0)]
Count = Annotated[int, Strict()]


class StrictModel(BaseModel):
    """Base of every input table: unknown keys refused, frozen, finite numbers only."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)


def with_defaults(model: type[BaseModel], name: str, **defaults) -> type[BaseModel]:
    """A subclass of ``model`` whose fields ``defaults`` have other default values.

    The types and ranges stay those declared once in ``model`` (validators are inherited), so
    two file formats can share one spec with context-specific defaults.
    """
    fields = {}
    for key, default in defaults.items():
        info = model.model_fields[key]
        fields[key] = (info.annotation, FieldInfo.merge_field_infos(info, default=default))
    return create_model(name, __base__=model, **fields)


def load_toml(path: str | os.PathLike, what: str) -> dict:
    """Read a TOML file; any problem is one InputError line naming the file."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: {what} not found")
    if not path.is_file():
        raise InputError(f"{path}: is not a file; expected a {what} (TOML)")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: is not UTF-8 text (byte {exc.start}); expected a {what} "
                         "saved as UTF-8 TOML") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None


# ---------------------------------------------------------------------------- error lines
def _loc_text(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif _is_tag(part):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def _is_tag(part) -> bool:
    """pydantic's location entries that name a union member or a validator, not a key."""
    text = str(part)
    return (text.startswith(("function-", "tagged-union", "union[", "constrained-"))
            or text in _UNION_TAGS)


#: location entries of union members: the vehicle types (tagged) and plain number types
_UNION_TAGS = {"moving_force", "sprung_mass", "model1", "model2", "model3", "int", "float",
               "str", "bool", "list", "tuple", "none", "literal"}

#: error types that only say "not this member of a union"; another member's error says more
_TYPE_ONLY = {"int_type", "float_type", "int_from_float", "none_required", "literal_error"}


def _first_error(errors: list[dict]) -> dict:
    """The error to show: an unknown key first (it explains the others), else the first
    location's most telling error (for ``int | float`` the float member's range message)."""
    unknown = [e for e in errors if e["type"] == "extra_forbidden"]
    if unknown:
        return unknown[0]
    first = _loc_text(errors[0]["loc"])
    same = [e for e in errors if _loc_text(e["loc"]) == first]
    telling = [e for e in same if e["type"] not in _TYPE_ONLY]
    return (telling or same)[0]


def _member(annotation, data):
    """The BaseModel type behind an annotation for the input ``data`` (unions resolved by a
    ``type`` tag when there is one)."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _member(get_args(annotation)[0], data)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in get_args(annotation) if a is not type(None)]
        models = [m for m in (_member(a, data) for a in members) if m is not None]
        tag = data.get("type") if isinstance(data, dict) else None
        for m in models:
            t = m.model_fields.get("type")
            if t is not None and get_origin(t.annotation) is Literal and \
                    tag in get_args(t.annotation):
                return m
        return models[0] if len(models) == 1 else None
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def allowed_keys(model: type[BaseModel], data, loc: tuple) -> list[str]:
    """The keys the table at ``loc`` (inside ``data`` validated by ``model``) accepts."""
    current, value = model, data
    for part in loc:
        if current is None or _is_tag(part):
            continue
        if isinstance(part, int):
            value = value[part] if isinstance(value, list) and part < len(value) else None
            continue
        info = current.model_fields.get(part)
        value = value.get(part) if isinstance(value, dict) else None
        if info is None:
            return []
        annotation = info.annotation
        if get_origin(annotation) in (list, dict):
            annotation = get_args(annotation)[-1]
        current = _member(annotation, value)
    if current is None:
        return []
    return [info.alias or key for key, info in current.model_fields.items()]


def error_line(source: str, exc: ValidationError, model: type[BaseModel] | None = None,
               data=None, doc: str | None = None) -> str:
    """One line for the first problem of ``exc`` (unknown keys first, they explain others)."""
    err = _first_error(exc.errors())
    loc = _loc_text(err["loc"])
    kind, got = err["type"], err.get("input")
    msg = err["msg"].removeprefix("Value error, ")
    if kind == "extra_forbidden":
        hint = ""
        if model is not None:
            keys = allowed_keys(model, data, tuple(err["loc"][:-1]))
            close = difflib.get_close_matches(str(err["loc"][-1]), keys, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        where = f" (see {doc})" if doc else ""
        return f"{source}: unknown key {loc!r} (value {got!r}){hint}; check its spelling{where}"
    if kind == "missing":
        return f"{source}: required key {loc!r} is missing"
    if kind == "value_error":
        return f"{source}: {msg}" if loc == "" or msg.startswith(loc.split(".")[0]) else \
            f"{source}: {loc}: {msg}"
    if isinstance(got, bool) and kind.endswith(("_type", "_parsing")):
        return (f"{source}: key {loc!r} = {str(got).lower()}: a boolean is not a number; "
                f"{plain_message(msg)}")
    shown = "" if isinstance(got, dict) else f" = {got!r}"
    return f"{source}: key {loc!r}{shown}: {plain_message(msg)}"


#: pydantic's bound phrases -> the project's wording ("expected >= 10")
_BOUNDS = (("greater than or equal to ", ">= "), ("less than or equal to ", "<= "),
           ("greater than ", "> "), ("less than ", "< "))


def plain_message(msg: str) -> str:
    """pydantic's "Input should be greater than or equal to 10." as the project words a
    check: "expected >= 10"."""
    text = msg.rstrip(".")
    if text.startswith("Input should be "):
        text = "expected " + text.removeprefix("Input should be ")
        for phrase, sign in _BOUNDS:
            text = text.replace("expected " + phrase, "expected " + sign, 1)
    return text


def validate(model, data, source: str, doc: str | None = None, annotation=None):
    """Validate ``data`` with a model class, or with a :class:`pydantic.TypeAdapter` of
    ``annotation`` (e.g. a tagged union); a failure is one InputError line
    (:func:`error_line`)."""
    try:
        if isinstance(model, TypeAdapter):
            return model.validate_python(data)
        return model.model_validate(data)
    except ValidationError as exc:
        root = _member(annotation, data) if annotation is not None else model
        root = root if isinstance(root, type) and issubclass(root, BaseModel) else None
        raise InputError(error_line(source, exc, root, data, doc)) from None
