"""How often a damaged recording changes the learned task without a word.

Seeded mutations of the sample demonstrations (a bit flipped, a run of bytes
overwritten, a slice cut out, the end cut off) are learned with the other
demonstrations of their task, in this process, and sorted into:

- refused: a clean error (``LiraError``);
- warned: a result, with a warning the undamaged task does not give;
- same: the same task as without the mutation (goals within 1e-9);
- silent: a different task and no warning — the case that must stay rare.

Run: ``python benchmarks/bench_mutations.py [--mutations 1700] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from lira_cli.demo.roles import RoleSpec
from lira_cli.demo.settings import Settings
from lira_cli.errors import LiraError
from lira_cli.learn.pipeline import learn
from lira_cli.model import TaskModel

SAMPLES = Path(__file__).resolve().parents[1] / "sample_data"
#: Sample tasks learned without flags, and their demonstrations.
TASKS = ["boxes", "cup", "fruit", "stacking"]


def demos(name: str) -> list[Path]:
    return sorted(p for p in (SAMPLES / name).iterdir() if p.name.startswith("demo"))


def fingerprint(model: TaskModel) -> list[tuple[object, ...]]:
    """What a user acts on: per segment, each candidate's status and goal."""
    return [
        (
            s.index,
            s.action_at_end,
            tuple(
                (tuple(c.frames), c.status, tuple(np.round(c.relative_goal.position, 9)))
                for c in s.candidates
            ),
        )
        for s in model.segments
    ]


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(data)
    kind = rng.integers(4)
    at = int(rng.integers(len(out)))
    if kind == 0:
        out[at] ^= 1 << int(rng.integers(8))
    elif kind == 1:
        length = int(rng.integers(1, 64))
        out[at : at + length] = bytes([int(rng.integers(256))]) * len(out[at : at + length])
    elif kind == 2:
        del out[at : at + int(rng.integers(1, 64))]
    else:
        del out[at:]
    return bytes(out)


def learned(paths: list[Path], warnings: list[str]) -> TaskModel:
    return learn(paths, RoleSpec(), Settings(), warn=warnings.append)


def storage_file(path: Path) -> Path:
    """The file to damage: the recording itself, or a bag directory's storage file."""
    if path.is_dir():
        return next(p for p in sorted(path.iterdir()) if p.suffix in (".db3", ".mcap"))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--mutations", type=int, default=1700)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    outcomes: Counter[str] = Counter()
    by_task: dict[str, Counter[str]] = {name: Counter() for name in TASKS}
    references = {}
    usual: dict[str, set[str]] = {}
    for name in TASKS:
        said: list[str] = []
        references[name] = fingerprint(learned(demos(name), said))
        usual[name] = set(said)
    with tempfile.TemporaryDirectory() as tmp:
        for n in range(args.mutations):
            name = TASKS[n % len(TASKS)]
            paths = demos(name)
            which = int(rng.integers(len(paths)))
            source = paths[which]
            copy = Path(tmp) / f"m{n}"
            if source.is_dir():
                copy.mkdir()
                for item in source.iterdir():
                    (copy / item.name).write_bytes(item.read_bytes())
                target = storage_file(copy)
            else:
                copy = copy.with_suffix(source.suffix)
                copy.write_bytes(source.read_bytes())
                target = copy
            target.write_bytes(mutate(target.read_bytes(), rng))
            trial = [copy if i == which else p for i, p in enumerate(paths)]
            warnings: list[str] = []
            try:
                result = fingerprint(learned(trial, warnings))
            except LiraError:
                outcome = "refused"
            else:
                new = {w.replace(str(copy), str(source)) for w in warnings} - usual[name]
                if new:
                    outcome = "warned"
                elif result == references[name]:
                    outcome = "same"
                else:
                    outcome = "silent"
            outcomes[outcome] += 1
            by_task[name][outcome] += 1
    total = sum(outcomes.values())
    print(f"{total} mutations of the sample demonstrations ({', '.join(TASKS)}), seed {args.seed}")
    for outcome in ("refused", "warned", "same", "silent"):
        print(f"  {outcome:8s} {outcomes[outcome]:5d}  {100 * outcomes[outcome] / total:5.1f} %")
    for name, counts in by_task.items():
        print(f"  {name}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))


if __name__ == "__main__":
    main()
