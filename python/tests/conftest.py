"""Shared fixtures: the `hst` binary the package is compared with."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def hst_bin():
    """The `hst` binary: $HST_BIN (must exist when set, as in CI), else
    target/release/hst of the repository or `hst` on PATH; else the test
    is skipped."""
    given = os.environ.get("HST_BIN")
    if given:
        assert pathlib.Path(given).is_file(), f"HST_BIN={given} is not a file"
        return given
    for candidate in [ROOT / "target" / "release" / "hst", shutil.which("hst")]:
        if candidate and pathlib.Path(candidate).is_file():
            return str(candidate)
    pytest.skip("no hst binary (set HST_BIN)")
