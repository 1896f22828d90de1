"""The package's layering: which subpackage may import what (README, Development)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "lira_cli"

#: Subpackage (or top-level module) to the lira subpackages it may import.
MAY_IMPORT: dict[str, set[str]] = {
    "errors": set(),
    "arrays": set(),
    "lazy": set(),
    "parallel": {"errors", "fingerprint"},
    "fingerprint": set(),
    "geometry": {"errors", "arrays"},
    "recording": {"errors", "arrays"},
    "extract": {"errors", "arrays", "geometry", "recording"},
    "model": {"errors", "geometry", "lazy"},
    "demo": {"errors", "geometry", "recording", "extract", "model"},
    "learn": {"errors", "geometry", "demo", "model", "parallel", "fingerprint", "lazy"},
    "query": {"errors", "arrays", "geometry", "demo", "learn", "model", "lazy"},
    "study": {"errors", "geometry", "model", "query"},
    "writing": {"errors", "recording"},
    "sim": {"errors", "geometry", "writing", "recording"},
    "survey": {"errors", "demo", "extract", "fingerprint", "parallel", "recording"},
    "view": {"errors", "geometry", "demo", "model", "query", "fingerprint"},
    "live": {"errors", "geometry", "recording", "writing", "extract", "demo", "model", "query"},
}
#: Third-party libraries and the only places that may import them.
LIBRARIES = {
    "mcap": {"recording", "writing"},
    "rosbags": {"recording", "writing"},
    "typer": {"cli"},
    "rich": {"cli"},
    "foxglove": {"view", "sim"},
    "websockets": {"live"},
    "matplotlib": {"view"},
}


def _imports(path: Path) -> list[tuple[str, int]]:
    """Absolute names of every module ``path`` imports (relative ones resolved), with levels."""
    module = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(module.parts)
    package = parts[:-1]  # a module's package; for __init__.py, the package itself
    names = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names += [(alias.name, 0) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
                if not node.module:
                    names += [(f"{target}.{alias.name}", node.level) for alias in node.names]
                    continue
            else:
                target = node.module or ""
            names.append((target, node.level))
    return names


def _room(path: Path) -> str:
    relative = path.relative_to(PACKAGE)
    return relative.parts[0].removesuffix(".py")


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if _room(p) not in ("__init__", "__main__"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_module_imports_only_what_its_layer_may(path: Path) -> None:
    room = _room(path)
    allowed = MAY_IMPORT.get(room)
    for name, _ in _imports(path):
        top = name.split(".")[0]
        if top in LIBRARIES:
            assert room in LIBRARIES[top], f"{path.relative_to(PACKAGE)} imports {name}"
        if (
            top == "lira_cli"
            and allowed is not None
            and name not in ("lira_cli", "lira_cli.__version__")
        ):
            other = name.split(".")[1]
            assert other == room or other in allowed, (
                f"{path.relative_to(PACKAGE)} ({room}) imports {name}"
            )


#: The command-line room: one module per command (or small family), assembled in ``app``.
COMMAND_MODULES = {
    "learn": "learn",
    "topics": "topics",
    "inspect": "inspect",
    "query": "query",
    "history": "history",
    "view": "view",
    "plot": "view",
    "simulate": "simulate",
}
CLI = PACKAGE / "cli"


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function's body, without its signature, decorators and docstring."""
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    if not body:
        return 0
    return (body[-1].end_lineno or body[-1].lineno) - body[0].lineno + 1


def _functions(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        (node.name, _body_lines(node))
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
    ]


@pytest.mark.parametrize(("command", "module"), sorted(COMMAND_MODULES.items()))
def test_each_command_lives_in_its_own_module(command: str, module: str) -> None:
    from lira_cli.cli.app import app

    registered = {
        (c.name or (c.callback.__name__ if c.callback else "")): c.callback
        for c in app.registered_commands
    }
    callback = registered[command]
    assert callback is not None
    assert callback.__module__ == f"lira_cli.cli.{module}"


@pytest.mark.parametrize("path", sorted(CLI.glob("*.py")), ids=lambda p: p.name)
def test_command_modules_import_no_other_command(path: Path) -> None:
    """Only ``app`` assembles the commands: no command module imports another (no loop)."""
    if path.stem == "app":
        return
    commands = set(COMMAND_MODULES.values()) - {path.stem}
    for name, _ in _imports(path):
        if name.startswith("lira_cli.cli."):
            assert name.split(".")[2] not in commands, f"cli/{path.name} imports {name}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_and_functions_stay_small(path: Path) -> None:
    """cli/: modules of at most 300 lines, bodies of at most 60; elsewhere 450 and 80."""
    in_cli = _room(path) == "cli"
    most_lines, most_body = (300, 60) if in_cli else (450, 80)
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= most_lines, f"{path.relative_to(PACKAGE)} has {lines} lines"
    for name, body in _functions(path):
        assert body <= most_body, f"{path.relative_to(PACKAGE)}: {name} has a body of {body} lines"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_class_is_over_250_lines(path: Path) -> None:
    """A class does one thing: at most 250 lines, its docstring and comments included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            assert node.end_lineno is not None
            lines = node.end_lineno - node.lineno + 1
            assert lines <= 250, f"{path.relative_to(PACKAGE)}: class {node.name} has {lines} lines"


@pytest.mark.parametrize("command", [[], ["simulate"], ["history"], ["inspect"]])
def test_help_is_shown_without_numpy_or_scipy(command: list[str]) -> None:
    """Help fills in the settings' defaults from modules that load none of the core (typer
    itself loads pydantic for a command's help; the help of learn, topics and query names the
    end-effector types of the readers' registry, which loads numpy)."""
    import subprocess
    import sys

    heavy = ("numpy", "scipy", "mcap", "rosbags") + (() if command else ("pydantic",))
    code = (
        "import sys\nfrom lira_cli.cli import app\n"
        f"try:\n    app({[*command, '--help']!r})\nexcept SystemExit:\n    pass\n"
        f"print(sorted(m for m in {heavy!r} if m in sys.modules), file=sys.stderr)"
    )
    shown = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "Usage: lira" in shown.stdout
    assert "{" not in shown.stdout
    assert shown.stderr.strip() == "[]"


def test_the_command_line_loads_none_of_the_core_before_a_command_runs() -> None:
    """``lira --help`` and parser errors answer before numpy, scipy or pydantic load."""
    import subprocess
    import sys

    code = (
        "import sys; from lira_cli.cli import app; "
        "print(sorted(m for m in ('numpy', 'scipy', 'pydantic', 'mcap', 'rosbags') if m in sys.modules))"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()

    assert loaded == "[]"


def _module_name(path: Path) -> str:
    name = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return name.removesuffix(".__init__")


#: Pairs allowed to name each other: none.
MUTUAL_ALLOWED: set[tuple[str, str]] = set()


def test_no_two_modules_import_each_other() -> None:
    names = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    imports = {
        name: {
            target
            for imported, _ in _imports(path)
            for target in (imported, imported.rsplit(".", 1)[0])
            if target in names and target != name and names[target].name != "__init__.py"
        }
        for name, path in names.items()
    }
    mutual = {
        tuple(sorted((a, b))) for a, targets in imports.items() for b in targets if a in imports[b]
    }
    assert mutual <= MUTUAL_ALLOWED, sorted(mutual - MUTUAL_ALLOWED)
