"""lira: learn pick-and-place goals from few demonstrations, and ask instead of guessing.

An implementation of LIRA, "Learning Interactively to Resolve Ambiguity in
Reference Frame Selection" (Franzese, Celemin, Kober; CoRL 2020).
"""

#: The one place the version is written: pyproject.toml reads it from here (asking the
#: installed metadata for it would cost every command the import of importlib.metadata).
__version__ = "0.1.0"
