"""A configuration naming a policy file is identified by the file's content, not its
path (issue 28): a league's offline arms get the same learners, seeds and
``config_digest`` wherever its directory lies, and another file gets others."""

from __future__ import annotations

import shutil
from pathlib import Path

import sins
from sins.config import config_digest, identity_dump


def _config(path: Path, kind: str = "policy") -> sins.Config:
    return sins.Config(learner={"kind": kind, "policy": str(path)})


def test_the_same_file_anywhere_is_one_identity_and_another_file_another(
    tmp_path: Path,
) -> None:
    a = tmp_path / "a" / "policy.npz"
    a.parent.mkdir()
    a.write_bytes(b"one policy")
    b = tmp_path / "elsewhere" / "copy.npz"
    b.parent.mkdir()
    shutil.copyfile(a, b)
    assert config_digest(_config(a)) == config_digest(_config(b))
    assert identity_dump(_config(a))["learner"]["policy"].startswith("sha256:")
    b.write_bytes(b"another policy")
    assert config_digest(_config(a)) != config_digest(_config(b))
    assert config_digest(_config(a, "tuned")) != config_digest(_config(a))


def test_a_missing_file_is_identified_by_its_name(tmp_path: Path) -> None:
    missing = tmp_path / "missing.npz"
    assert identity_dump(_config(missing))["learner"]["policy"] == str(missing)
