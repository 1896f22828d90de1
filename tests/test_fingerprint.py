"""Fingerprints of recordings: the SHA-256 of their bytes, from the helper process or here."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from lira_cli import fingerprint as fp


@pytest.mark.parametrize(
    ("helper_above", "helper"),
    [(0, True), (1 << 40, True), (0, False)],
    ids=["helper process", "in process", "here, while workers read"],
)
def test_fingerprints_are_the_sha256_of_the_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, helper_above: int, helper: bool
) -> None:
    monkeypatch.setattr(fp, "HELPER_ABOVE", helper_above)
    one = tmp_path / "one.bag"
    one.write_bytes(b"x" * 3_000_000)
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "b.mcap").write_bytes(b"second")
    (bag / "a.yaml").write_bytes(b"first")
    missing = tmp_path / "missing.bag"

    hashes = fp.Fingerprints([one, bag, missing], helper=helper)
    if not helper:
        hashes.wait()  # as lira learn does while its workers read the recordings

    assert hashes(one) == hashlib.sha256(b"x" * 3_000_000).hexdigest()
    assert hashes(bag) == hashlib.sha256(b"firstsecond").hexdigest()
    with pytest.raises(FileNotFoundError):
        hashes(missing)
