"""Shared fixtures: the repository, the rotordx binary (for `dataset merge` and the CLI
comparisons), scratch directories."""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def rotordx_bin() -> str:
    """The CLI: $ROTORDX_BIN, else target/release/rotordx of this repository, else on PATH.
    Missing is a failure, not a skip: the tests compare the package with the CLI."""
    for cand in (os.environ.get("ROTORDX_BIN"), REPO / "target/release/rotordx", shutil.which("rotordx")):
        if cand and pathlib.Path(cand).is_file():
            return str(cand)
    pytest.fail("no rotordx binary: run `cargo build --release` first or set ROTORDX_BIN")
