"""Break one promise of the core at a time and check that a test notices.

Each mutation is a textual patch of one core module (``query/``, ``learn/``,
``demo/``, ``recording/``): an exact snippet of today's code and what it
becomes. For each, the working tree (tracked and untracked files, not
ignored ones) is copied into a temporary directory, the snippet is replaced
there, and pytest runs in the copy (``PYTHONPATH`` and the working directory
are the copy, so its ``lira_cli`` is the one imported: the script checks it).
A mutation is *caught* when at least one test fails, *missed* when all pass.
A snippet that is not found exactly once is an error: the code moved, and the
mutation must be updated rather than silently testing nothing.

Run from the repository root:

    python benchmarks/mutate.py              # each mutation against its tests
    python benchmarks/mutate.py --full       # each mutation against the whole suite
    python benchmarks/mutate.py --baseline   # first check the unmutated copy passes them
    python benchmarks/mutate.py --only doubt-level --only temporal-factor

The exit code is 1 when a mutation is missed, 2 when a snippet is not found,
0 when every mutation is caught.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """One deliberate change of the core and the promise it breaks."""

    name: str
    path: str
    old: str
    new: str
    promise: str
    #: The tests that must notice (pytest node ids or files), run unless ``--full``.
    tests: tuple[str, ...]


MUTATIONS = [
    Mutation(
        name="group-goal-is-mean",
        path="lira_cli/query/grouping.py",
        old="                position=placed.positions[centre],\n",
        new="                position=placed.positions[np.split(by_group, starts[1:])[label]].mean(axis=0),\n",
        promise="the goal executed for a group is exactly its centre's goal, never an average",
        tests=("tests/query/test_group_goal.py", "tests/query/test_grouping.py"),
    ),
    Mutation(
        name="keep-level-90",
        path="lira_cli/learn/ranking.py",
        old="KEEP_LEVEL = 0.01\n",
        new="KEEP_LEVEL = 0.10\n",
        promise="candidates are kept up to the 99th percentile of the variance ratio",
        tests=("tests/learn/test_ranking.py",),
    ),
    Mutation(
        name="no-f-test",
        path="lira_cli/learn/ranking.py",
        old="    return _ratio(n_demos, KEEP_LEVEL)\n",
        new="    return 1.0\n",
        promise="ranking is scaled to the noise the demonstrations show (the F test)",
        tests=("tests/learn/test_ranking.py",),
    ),
    Mutation(
        name="doubt-level",
        path="lira_cli/learn/ranking.py",
        old="DOUBT_LEVEL = 1e-4\n",
        new="DOUBT_LEVEL = 1e-2\n",
        promise="an eliminated candidate is doubtful up to the 99.99th percentile",
        tests=("tests/learn/test_ranking.py", "tests/query/test_doubt.py"),
    ),
    Mutation(
        name="carried-drift-x10",
        path="lira_cli/demo/segmentation.py",
        old="    return bool(drift < settings.manipulation_distance and",
        new="    return bool(drift < 10 * settings.manipulation_distance and",
        promise="a frame is carried only if it stays within the manipulation distance of the gripper",
        tests=("tests/demo/test_segmentation.py",),
    ),
    Mutation(
        name="manipulation-distance-default",
        path="lira_cli/demo/settings.py",
        old="manipulation_distance: float = 0.02\n",
        new="manipulation_distance: float = 0.2\n",
        promise="the default manipulation distance is 2 cm",
        tests=("tests/demo/test_segmentation.py",),
    ),
    Mutation(
        name="temporal-factor",
        path="lira_cli/query/priors.py",
        old="TEMPORAL_FACTOR = 2.0\n",
        new="TEMPORAL_FACTOR = 1.0\n",
        promise="candidates on the frame of the previous grasp or release weigh twice",
        tests=("tests/query/test_priors.py",),
    ),
    Mutation(
        name="no-origin-prior",
        path="lira_cli/query/priors.py",
        old="    w = np.exp(-np.where(np.isfinite(distances), distances, 1e3) / ORIGIN_SCALE)\n",
        new="    w = np.ones(len(candidates))\n",
        promise="a goal near its frame's origin is more likely (the distance-to-origin prior)",
        tests=("tests/query/test_priors.py",),
    ),
    Mutation(
        name="mcap-chunk-crc",
        path="lira_cli/recording/mcap_walk.py",
        old="    if crc and zlib.crc32(data) != crc:\n",
        new="    if False:\n",
        promise="an MCAP chunk whose CRC does not match is damage",
        tests=(
            "tests/recording/test_damage.py::test_a_corrupt_chunk_is_damage_not_garbage",
            "tests/recording/test_damage.py::test_a_flipped_byte_in_an_uncompressed_mcap_chunk_is_damage_found_by_its_crc",
        ),
    ),
]


class SnippetError(Exception):
    """A mutation's snippet is not in its file exactly once."""


def copy_tree(into: Path) -> None:
    """The working tree as git sees it (tracked and untracked, not ignored) copied into ``into``."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout
    for name in filter(None, listed.decode().split("\0")):
        source = ROOT / name
        if not source.is_file():
            continue  # deleted in the working tree
        target = into / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)


def apply(mutation: Mutation, tree: Path) -> None:
    path = tree / mutation.path
    text = path.read_text()
    count = text.count(mutation.old)
    if count != 1:
        msg = (
            f"{mutation.name}: the snippet {mutation.old.strip()!r} is in {mutation.path} "
            f"{count} times, not once; update the mutation to the code as it is now"
        )
        raise SnippetError(msg)
    path.write_text(text.replace(mutation.old, mutation.new))


def environment(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tree), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.pop("LIRA_TRACEBACK", None)
    return env


def check_import(tree: Path) -> None:
    """Make sure the copy's package is the one the tests import, not the installed one."""
    found = subprocess.run(
        [sys.executable, "-c", "import lira_cli; print(lira_cli.__file__)"],
        cwd=tree,
        env=environment(tree),
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    if not Path(found).resolve().is_relative_to(tree.resolve()):
        msg = f"the copy imports lira_cli from {found}, not from {tree}"
        raise RuntimeError(msg)


def run_tests(tree: Path, tests: list[str], stop_early: bool) -> tuple[int, list[str], str]:
    """``(exit code, failing test ids, last lines of output)`` of pytest in ``tree``."""
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", *tests]
    if stop_early:
        command.append("-x")
    done = subprocess.run(
        command, cwd=tree, env=environment(tree), capture_output=True, text=True, check=False
    )
    failed = [
        m.group(1) for m in re.finditer(r"^(?:FAILED|ERROR) (\S+)", done.stdout, re.MULTILINE)
    ]
    tail = "\n".join(done.stdout.strip().splitlines()[-1:])
    return done.returncode, failed, tail


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--full", action="store_true", help="run the whole suite per mutation")
    parser.add_argument(
        "--baseline", action="store_true", help="first run the tests on the unmutated copy"
    )
    parser.add_argument(
        "--only", action="append", default=[], metavar="NAME", help="only this mutation"
    )
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    args = parser.parse_args()
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    unknown = set(args.only) - {m.name for m in MUTATIONS}
    if unknown:
        parser.error(f"unknown mutation(s): {', '.join(sorted(unknown))}")
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:32} {m.path}: {m.promise}")
        return 0

    missed, broken = [], []
    with tempfile.TemporaryDirectory(prefix="lira-mutants-") as scratch:
        pristine = Path(scratch) / "pristine"
        copy_tree(pristine)
        check_import(pristine)
        if args.baseline:
            tests = [] if args.full else sorted({t for m in chosen for t in m.tests})
            code, failed, tail = run_tests(pristine, tests, stop_early=False)
            print(f"baseline (no mutation): {'passes' if code == 0 else 'FAILS'}: {tail}")
            if code != 0:
                print("  failing: " + ", ".join(failed))
                return 1
        for mutation in chosen:
            tree = Path(scratch) / mutation.name
            shutil.copytree(pristine, tree)
            try:
                apply(mutation, tree)
            except SnippetError as error:
                print(f"ERROR   {mutation.name}: {error}")
                broken.append(mutation.name)
                continue
            started = time.monotonic()
            tests = [] if args.full else list(mutation.tests)
            code, failed, tail = run_tests(tree, tests, stop_early=args.full)
            seconds = time.monotonic() - started
            caught = code != 0
            print(
                f"{'caught' if caught else 'MISSED'}  {mutation.name} ({mutation.path}, {seconds:.0f} s): "
                f"{mutation.promise}"
            )
            if caught:
                for test in failed:
                    print(f"          {test}")
                if not failed:
                    print(f"          pytest: {tail}")
            else:
                missed.append(mutation.name)
            shutil.rmtree(tree)
    print(
        f"{len(chosen) - len(missed) - len(broken)} of {len(chosen)} mutations caught"
        + (f"; missed: {', '.join(missed)}" if missed else "")
        + (f"; snippet not found: {', '.join(broken)}" if broken else "")
    )
    if broken:
        return 2
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
