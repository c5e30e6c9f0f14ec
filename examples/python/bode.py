"""The drive linearised at an operating point of the `pi-scheduled` run
(hst_drive.linearize, exact Jacobians of eq. 16), with python-control:
its poles, the Bode plot of u_P -> ω_M, and the margins of the loop that
examples/python/python_pi.py closes (PI on the speed, pressure feedback).

    pip install control matplotlib
    python examples/python/bode.py [out.png]
"""

import sys

import control
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hst_drive  # noqa: E402

KP, KI, K_DP = 0.005, 0.005, 0.0005  # python_pi.py's gains (K_DP per bar)

# the operating point of the pi-scheduled run at t = 3 s (the drive accelerating)
A, B, C, D = hst_drive.linearize("paper", t_s=3.0, set={"controller.kind": "pi-scheduled"})
plant = control.ss(A, B, C, D)
print("state", hst_drive.LINEAR_STATES, "input", hst_drive.LINEAR_INPUTS,
      "output", hst_drive.LINEAR_OUTPUTS)
print("poles [1/s]:", np.round(control.poles(plant), 3))

# u_P -> (Δp, ω_M), with the pressure feedback u_P -= K_DP Δp[bar] closed
pump = control.feedback(plant[:, 0], np.array([[K_DP * 1e-5, 0.0]]))
g = pump[1, 0]                                    # u_P -> ω_M
loop = control.tf([KP, KI], [1, 0]) * g           # the PI times the plant
gm, pm, wcg, wcp = control.margin(loop)
print(f"PI loop: gain margin {20 * np.log10(gm):.1f} dB at {wcg:.3g} rad/s, "
      f"phase margin {pm:.1f}° at {wcp:.3g} rad/s")

control.bode_plot([g, loop], omega=np.logspace(-1, 3, 400), dB=True)
plt.suptitle("u_P → ω_M (with pressure feedback) and the PI loop; paper, t = 3 s")
out = sys.argv[1] if len(sys.argv) > 1 else "bode_up_omega.png"
plt.savefig(out, dpi=100)
print(f"wrote {out}")
