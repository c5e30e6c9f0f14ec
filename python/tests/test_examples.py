"""The scripts of examples/python/ run (each where its imports are installed)."""

import importlib.util
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"


@pytest.mark.parametrize(
    "script, needs, args",
    [
        ("python_pi.py", [], []),
        ("monte_carlo.py", ["pandas"], ["4"]),
        ("fig7.py", ["matplotlib"], ["{tmp}/fig7.png"]),
        ("bode.py", ["control", "matplotlib"], ["{tmp}/bode.png"]),
    ],
)
def test_example_runs(script, needs, args, tmp_path):
    for module in needs:
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is not installed")
    argv = [a.format(tmp=tmp_path) for a in args]
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *argv],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout
