"""Shared fixtures: the `hst` binary the package is compared with."""

import os
import pathlib
import shutil
import subprocess
import sys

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


@pytest.fixture
def interrupted_after():
    """A function that runs `call` (Python source: a long hst_drive call)
    in a fresh interpreter after `setup`, sends that process SIGINT
    `delay_s` after the call began and returns the seconds from the signal
    until KeyboardInterrupt arrived; it fails if the call finished first
    or raised anything else."""

    def run(call, setup="", delay_s=0.3, timeout_s=120):
        script = "\n".join([
            "import os, signal, threading, time, hst_drive",
            # Python's own Ctrl-C handler, also where SIGINT was inherited
            # ignored (a CI job started in the background, say)
            "signal.signal(signal.SIGINT, signal.default_int_handler)",
            setup,
            "sent = []",
            "def fire():",
            "    sent.append(time.monotonic())",
            "    os.kill(os.getpid(), signal.SIGINT)",
            f"threading.Timer({delay_s!r}, fire).start()",
            "try:",
            f"    {call}",
            "    print('finished')",
            "except KeyboardInterrupt:",
            "    print('interrupted after', time.monotonic() - sent[0])",
        ])
        done = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, timeout=timeout_s
        )
        assert done.returncode == 0, done.stderr
        assert "interrupted after" in done.stdout, done.stdout
        return float(done.stdout.split()[-1])

    return run
