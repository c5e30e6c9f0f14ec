"""A small Monte-Carlo campaign into pandas: the `paper` scenario over
random truth deviations (leakage, bulk modulus, inertia), one run each,
the metrics as a DataFrame.

    pip install pandas
    python examples/python/monte_carlo.py [runs]
"""

import sys

import numpy as np
import pandas as pd

import hst_drive

n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
rng = np.random.default_rng(1)
rows = []
for i in range(n):
    draw = {
        "truth.scale.internal_leakage_m3_per_s_pa": float(rng.uniform(0.5, 2.0)),
        "truth.scale.bulk_modulus_bar": float(rng.uniform(0.7, 1.3)),
        "truth.scale.vehicle_mass_kg": float(rng.uniform(0.8, 1.5)),
        "sensors.seed": i,
    }
    try:
        m = hst_drive.run("paper", set=draw).metrics
        rows.append({**draw, **m, "status": "ok"})
    except hst_drive.SimulationError as e:
        rows.append({**draw, "status": f"diverged at t = {e.t_s}"})
frame = pd.DataFrame(rows)
print(frame[["omega_err_max_rad_s", "dp_err_max_bar", "omega_err_rms_rad_s"]].describe())
print(frame["status"].value_counts())
