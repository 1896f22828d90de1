"""Command-line values of plain types converted directly, not through pydantic.

Typer (0.29) converts every parameter's value with a pydantic TypeAdapter that
it builds on each run: for ``lira learn`` that is nineteen adapters and the
import of pydantic, about 95 ms before the command starts, on the way to the
worker processes that read the recordings. lira's commands take strings,
numbers, paths, flags, choices and lists of them; those are converted here at
once. Whatever these conversions do not take as it is (another type, a bound
not met, a path typer must check further) goes through typer's own adapter,
so every error message and every value typer gives stays its own. A test
compares both on every parameter of every command.

If typer's internals are not what this expects, :func:`install` leaves typer as it is.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

#: What a conversion returns for a value it leaves to typer.
REFUSED: Any = object()

Convert = Callable[[Any], Any]

_INTEGER = re.compile(r"[-+]?[0-9]+")
_DECIMAL = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


def _bounded(number: float, info: Any) -> bool:
    return (info.min is None or number >= info.min) and (info.max is None or number <= info.max)


def _number(kind: type[int] | type[float], written: re.Pattern[str], info: Any) -> Convert:
    """A number of ``kind`` (a bool is no int here), or its text as ``written`` takes it,
    within the parameter's bounds."""

    def convert(value: Any) -> Any:
        if type(value) is kind:
            number = value
        elif isinstance(value, str) and written.fullmatch(value):
            number = kind(value)
        else:
            return REFUSED
        return number if _bounded(number, info) else REFUSED

    return convert


def _path(info: Any) -> Convert | None:
    # Only what typer does for a path without checks of its own: a Path, and the
    # refusal of an existing file that cannot be read (left to typer to say so).
    checks = (info.exists, info.resolve_path, info.allow_dash, info.writable, info.path_type)
    if any(checks) or not (info.file_okay and info.dir_okay):
        return None

    def convert(value: Any) -> Any:
        if not isinstance(value, str | Path):
            return REFUSED
        path = Path(value)
        if info.readable and path.exists() and not os.access(path, os.R_OK):
            return REFUSED
        return path

    return convert


def _same(kind: type) -> Convert:
    return lambda value: value if isinstance(value, kind) else REFUSED


def _choice(annotation: Any, info: Any) -> Convert | None:
    choices = get_args(annotation)
    if not info.case_sensitive or not all(isinstance(c, str) for c in choices):
        return None
    return lambda value: value if value in choices else REFUSED


#: The direct conversion of one value, by annotation, from the parameter's settings.
_LEAVES: dict[Any, Callable[[Any], Convert | None]] = {
    str: lambda _: _same(str),
    bool: lambda _: _same(bool),
    int: lambda info: None if info.clamp else _number(int, _INTEGER, info),
    float: lambda info: None if info.clamp else _number(float, _DECIMAL, info),
    Path: _path,
}


def _leaf(annotation: Any, info: Any) -> Convert | None:
    """The direct conversion of one value of ``annotation``, None for types left to typer."""
    if get_origin(annotation) is Literal:
        return _choice(annotation, info)
    make = _LEAVES.get(annotation)
    return make(info) if make is not None else None


def converter(annotation: Any, info: Any) -> Convert | None:
    """The direct conversion of a parameter's values, None when typer's own is needed."""
    if getattr(info, "parser", None) is not None or getattr(info, "click_type", None) is not None:
        return None
    if get_origin(annotation) is list:
        (item,) = get_args(annotation)
        one = _leaf(item, info)
        if one is None:
            return None

        def each(value: Any) -> Any:
            if not isinstance(value, list | tuple):
                return REFUSED
            converted = [one(v) for v in value]
            return REFUSED if any(c is REFUSED for c in converted) else converted

        return each
    return _leaf(annotation, info)


def install() -> None:
    """Let typer convert plain values directly (see the module's documentation)."""
    try:
        from typer import core  # noqa: PLC0415 - typer's internals, checked before use
        from typer._coercion import RuntimeParam, build_runtime_param  # noqa: PLC0415
    except ImportError:
        return
    parameter = getattr(core, "_TyperParameter", None)
    if parameter is None or not hasattr(parameter, "get_runtime_param"):
        return

    @dataclass(frozen=True)
    class Direct(RuntimeParam):
        convert: Convert
        descriptor: Any

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            converted = self.convert(value)
            if converted is REFUSED:
                typer_own = build_runtime_param(self.descriptor)
                return typer_own._coerce_value(value, param=param, ctx=ctx)
            return converted

    def get_runtime_param(self: Any) -> Any:
        if self._runtime_param is None:
            descriptor = self.type_descriptor
            convert = None
            if descriptor.file_annotation is None:
                convert = converter(descriptor.annotation, descriptor.parameter_info)
            self._runtime_param = (
                build_runtime_param(descriptor)
                if convert is None
                else Direct(
                    annotation=descriptor.annotation,
                    parameter_info=descriptor.parameter_info,
                    convert=convert,
                    descriptor=descriptor,
                )
            )
        return self._runtime_param

    parameter.get_runtime_param = get_runtime_param
