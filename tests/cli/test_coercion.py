"""Command-line values converted without pydantic give what typer's own conversion gives."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import pytest
import typer.main
from typer._coercion import build_runtime_param

from lira_cli.cli import coercion
from lira_cli.cli.app import app

SAMPLES: dict[Any, list[Any]] = {
    str: ["box", "", "ü", "-"],
    int: ["0", "1", "-3", "007", "65535", "65536", "1.5", "x", " 2", "1_0", 3],
    float: ["0", "0.5", "-1e-3", ".5", "5.", "1e3", "inf", "nan", "1_0", "x", " 1", "", 0.25, 2],
    Path: ["task.json", "-", "/no/such/dir/x", "", "."],
    bool: [True, False, "yes"],
}


def _parameters() -> Iterator[tuple[str, Any]]:
    def walk(command: Any, prefix: str) -> Iterator[tuple[str, Any]]:
        for param in getattr(command, "params", []):
            if hasattr(param, "type_descriptor"):
                yield f"{prefix}{param.name}", param
        for sub in getattr(command, "commands", {}).values():
            yield from walk(sub, f"{prefix}{sub.name}:")

    yield from walk(typer.main.get_command(app), "")


def _samples(annotation: Any, readable: Path) -> list[Any]:
    if get_origin(annotation) is list:
        (item,) = get_args(annotation)
        one = _samples(item, readable)
        return [tuple(one[:2]), tuple(one), (), [one[0]], one[0]]
    if get_origin(annotation) is Literal:
        choices = list(get_args(annotation))
        return [*choices, choices[0].upper(), "x", ""]
    extra = [str(readable), readable] if annotation is Path else []
    return [*SAMPLES.get(annotation, ["x"]), *extra]


def _outcome(convert: Any, value: Any, param: Any, ctx: Any) -> tuple[str, Any]:
    try:
        result = convert._coerce_value(value, param=param, ctx=ctx)
    except Exception as err:  # noqa: BLE001 - the error is what is compared
        return "error", (type(err).__name__, str(err))
    return "value", (type(result).__name__, repr(result))  # repr: NaN equals NaN


PARAMETERS = list(_parameters())


@pytest.mark.parametrize(("name", "param"), PARAMETERS, ids=[n for n, _ in PARAMETERS])
def test_every_parameter_converts_as_typer_does(name: str, param: Any, tmp_path: Path) -> None:
    readable = tmp_path / "demo.bag"
    readable.write_bytes(b"#ROSBAG V2.0\n")
    ctx = typer.main.get_command(app).make_context("lira", [], resilient_parsing=True)
    descriptor = param.type_descriptor
    direct = param.get_runtime_param()
    typer_own = build_runtime_param(descriptor)
    for value in _samples(descriptor.annotation, readable):
        assert _outcome(direct, value, param, ctx) == _outcome(typer_own, value, param, ctx), (
            name,
            value,
        )


def test_the_plain_parameters_of_learn_are_converted_without_pydantic() -> None:
    learn = typer.main.get_command(app).commands["learn"]  # type: ignore[attr-defined]
    kinds = {type(p.get_runtime_param()).__name__ for p in learn.params}
    assert kinds == {"Direct"}
    # No pydantic before the command runs: a value converted the typer way imports it.
    script = (
        "import sys\n"
        "from lira_cli.cli.app import app\n"
        "import typer.main\n"
        "learn = typer.main.get_command(app).commands['learn']\n"
        "ctx = learn.make_context('learn', ['demo.bag', '--workers', '2', '--closed-below', '0.01'])\n"
        "print('pydantic' in sys.modules)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "False"


def test_a_refused_value_gets_typers_own_message(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "lira_cli", "learn", "x.bag", "--workers", "0"],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert result.returncode == 2
    assert "--workers" in result.stderr
    assert ">=1" in result.stderr or "greater than or equal to 1" in result.stderr


def test_a_typer_without_the_expected_internals_is_left_as_it_is(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import typer.core

    monkeypatch.delattr(typer.core, "_TyperParameter")
    coercion.install()  # no error: nothing to change
