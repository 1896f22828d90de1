"""How often a damaged recording changes the learned task without a word.

Seeded mutations of the sample demonstrations (a bit flipped, a run of bytes
overwritten, a slice cut out, the end cut off) are learned with the other
demonstrations of their task, in this process, and sorted into:

- refused: a clean error (``LiraError``);
- warned: a result, with a warning the undamaged task does not give;
- same: the same task as without the mutation (goals within 1e-9);
- silent: a different task and no warning — the case that must stay rare.

Run: ``python benchmarks/bench_mutations.py [--mutations 1700] [--seed 0]``.

``--topics`` measures ``lira topics`` instead, on the recordings other tools
wrote (``../shared/real-recordings``): each is cut and mutated ``--per-input``
times, and its survey (every topic's types, count and span, the TF tree) is
compared with the undamaged one's. A warning, a clean error or the same
survey is fine; a different survey without a warning is silent. The closing
lines give the share of silent results per input.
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
from lira_cli.survey import Survey, survey

SAMPLES = Path(__file__).resolve().parents[1] / "sample_data"
REAL = Path(__file__).resolve().parents[2] / "shared" / "real-recordings"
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


def survey_fingerprint(found: Survey) -> tuple[object, ...]:
    """What a user reads in ``lira topics``: the topics with their counts and spans, the TF tree."""
    return (
        tuple(
            (t.topic, tuple(t.types), t.count, t.first, t.last, t.connections, t.problem)
            for t in found.topics
        ),
        tuple((f.frame, f.parent, f.static, f.samples) for f in found.frames),
    )


def cut(data: bytes, rng: np.random.Generator) -> bytes:
    """The end cut off somewhere (a killed recorder, an interrupted copy)."""
    return data[: int(rng.integers(len(data)))]


def real_inputs() -> list[Path]:
    return sorted(p for p in REAL.iterdir() if p.suffix in (".bag", ".mcap") or p.is_dir())


def copy_of(source: Path, copy: Path) -> tuple[Path, Path]:
    """A copy of a recording (file or bag directory) and the file in it to damage."""
    if source.is_dir():
        copy.mkdir()
        for item in source.iterdir():
            (copy / item.name).write_bytes(item.read_bytes())
        return copy, storage_file(copy)
    copy = copy.with_suffix(source.suffix)
    copy.write_bytes(source.read_bytes())
    return copy, copy


def topics_main(per_input: int, seed: int) -> None:
    """``lira topics`` of cut and mutated real recordings: how many differ without a warning."""
    rng = np.random.default_rng(seed)
    inputs = real_inputs()
    results: dict[str, Counter[str]] = {p.name: Counter() for p in inputs}
    with tempfile.TemporaryDirectory() as tmp:
        for source in inputs:
            reference = survey(source, RoleSpec())
            expected, usual = survey_fingerprint(reference), set(reference.warnings)
            for n in range(per_input):
                copy, target = copy_of(source, Path(tmp) / f"{source.name}-{n}")
                data = target.read_bytes()
                target.write_bytes(cut(data, rng) if n % 2 else mutate(data, rng))
                try:
                    found = survey(copy, RoleSpec())
                except LiraError:
                    outcome = "refused"
                else:
                    new = {w.replace(str(copy), str(source)) for w in found.warnings} - usual
                    if new:
                        outcome = "warned"
                    elif survey_fingerprint(found) == expected:
                        outcome = "same"
                    else:
                        outcome = "silent"
                results[source.name][outcome] += 1
    total = sum(sum(c.values()) for c in results.values())
    print(f"lira topics of {total} cut or mutated real recordings ({per_input} each), seed {seed}")
    for name, counts in results.items():
        runs = sum(counts.values())
        print(
            f"  {name:28s} silent {counts['silent']:3d} of {runs} "
            f"({100 * counts['silent'] / runs:4.1f} %); "
            + ", ".join(f"{k} {counts[k]}" for k in ("refused", "warned", "same"))
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--mutations", type=int, default=1700)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--topics", action="store_true", help="lira topics of real recordings")
    parser.add_argument("--per-input", type=int, default=112)
    args = parser.parse_args()
    if args.topics:
        if not REAL.is_dir():
            parser.error(f"{REAL} is not there: the real recordings are needed for --topics")
        topics_main(args.per_input, args.seed)
        return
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
