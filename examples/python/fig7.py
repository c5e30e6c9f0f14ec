"""Fig. 7 of the paper from hst_drive.run: Δp with Δp_d, ω_M with ω_Md, and
the tracking errors, on the `paper` scenario.

    python examples/python/fig7.py [out.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import hst_drive  # noqa: E402

run = hst_drive.run("paper")
tr = run.trace
t = tr["t_s"]
fig, ax = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
ax[0, 0].plot(t, tr["dp_ref_bar"], label="Δp_d")
ax[0, 0].plot(t, tr["dp_bar"], "--", label="Δp")
ax[0, 0].set_ylabel("bar")
ax[0, 0].legend()
ax[0, 1].plot(t, tr["omega_ref_rad_s"], label="ω_Md")
ax[0, 1].plot(t, tr["omega_rad_s"], "--", label="ω_M")
ax[0, 1].set_ylabel("rad/s")
ax[0, 1].legend()
ax[1, 0].plot(t, tr["dp_ref_bar"] - tr["dp_bar"])
ax[1, 0].set_ylabel("e_Δp, bar")
ax[1, 1].plot(t, tr["omega_ref_rad_s"] - tr["omega_rad_s"])
ax[1, 1].set_ylabel("e_ω, rad/s")
for a in ax[1]:
    a.set_xlabel("t, s")
fig.suptitle("Fig. 7 – Tracking of pressure difference and motor speed")
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "fig7_tracking.png"
fig.savefig(out, dpi=100)
m = run.metrics
print(f"wrote {out}: max |e_ω| = {m['omega_err_max_rad_s']:.4f} rad/s, "
      f"max |e_Δp| = {m['dp_err_max_bar']:.3f} bar")
