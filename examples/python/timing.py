"""What the README's Python figures say, measured: hst_drive.run("paper")
warm (median of 7) and in a fresh interpreter (import, first run), and the
CLI `hst run paper` as a whole process (median of 7).

    python examples/python/timing.py [path/to/hst]
"""

import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
HST = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("HST_BIN", str(ROOT / "target" / "release" / "hst"))

fresh = subprocess.run(
    [sys.executable, "-c",
     "import time; t0 = time.perf_counter(); import hst_drive; t1 = time.perf_counter(); "
     "hst_drive.run('paper'); t2 = time.perf_counter(); print(t1 - t0, t2 - t1)"],
    capture_output=True, text=True, check=True,
)
import_s, first_s = map(float, fresh.stdout.split())

import hst_drive  # noqa: E402

hst_drive.run("paper")
warm = []
for _ in range(7):
    t = time.perf_counter()
    hst_drive.run("paper")
    warm.append(time.perf_counter() - t)

cli = []
with tempfile.TemporaryDirectory() as out:
    for _ in range(7):
        t = time.perf_counter()
        subprocess.run([HST, "run", "paper", "--out", out], check=True, capture_output=True)
        cli.append(time.perf_counter() - t)

print(f'hst_drive.run("paper"): {1e3 * statistics.median(warm):.1f} ms (median of 7, warm); '
      f"fresh interpreter: import {1e3 * import_s:.0f} ms, first run {1e3 * first_s:.0f} ms")
print(f"hst run paper (the process, files and figures): {1e3 * statistics.median(cli):.0f} ms (median of 7)")
