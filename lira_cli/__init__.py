"""lira: learn pick-and-place goals from few demonstrations, and ask instead of guessing.

An implementation of LIRA, "Learning Interactively to Resolve Ambiguity in
Reference Frame Selection" (Franzese, Celemin, Kober; CoRL 2020).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lira-cli")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"
