"""Package namespaces that import their modules on first use.

A package lists its names once (for type checkers, under ``TYPE_CHECKING``)
and sets ``__getattr__ = lazy_attributes(__name__, homes)``: a name is then
taken from the first of its home modules that has it when it is first asked
for, so that ``lira --help`` starts before numpy, scipy or pydantic load.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Collection, Sequence
from typing import Any


def lazy_attributes(
    package: str, homes: Sequence[str], names: Collection[str] | None = None
) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package``: public names (only ``names``, if given)
    from the first of the submodules ``homes`` that defines them."""

    def attribute(name: str) -> Any:
        if not name.startswith("_") and (names is None or name in names):
            for home in homes:
                module = importlib.import_module(f".{home}", package)
                if name in vars(module):
                    return vars(module)[name]
        msg = f"module {package!r} has no attribute {name!r}"
        raise AttributeError(msg)

    return attribute
