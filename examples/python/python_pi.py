"""A PI speed controller written in Python, closed around hst's plant
(hst_drive.Plant, the `paper` scenario's truth with its sensors): flow
feed-forward, PI on the speed error, pressure feedback for damping, the
motor held at full displacement. The reference ramps to 20 rad/s.

    python examples/python/python_pi.py
"""

import math

import hst_drive

DURATION_S = 10.0
KP, KI = 0.005, 0.005          # per rad/s, per rad
K_DP = 0.0005                  # per bar: pressure feedback (damps the line's resonance)
COUNTS_PER_REV = 4096          # the scenario's sensors.encoder_counts_per_rev
V_RATIO = 80.0 / 56.0          # motor over pump displacement, cm³/rev

plant = hst_drive.Plant("paper", set={"duration_s": DURATION_S})
ts = plant.sample_time_s
integral, prev_count, worst = 0.0, None, 0.0
reading = plant.reading
for k in range(int(DURATION_S / ts)):
    t = k * ts
    omega_ref = 20.0 * min(1.0, max(0.0, (t - 1.0) / 3.0))  # rad/s
    s = reading["sensors"]
    count = s["encoder_count"]
    omega = 0.0 if prev_count is None else (count - prev_count) * 2 * math.pi / COUNTS_PER_REV / ts
    prev_count = count
    dp_bar = (s["p_a_pa"] - s["p_b_pa"]) * 1e-5
    e = omega_ref - omega
    u_p = V_RATIO * omega_ref / s["pump_speed_rad_s"] + KP * e + KI * integral - K_DP * dp_bar
    if -1.0 < u_p < 1.0:       # anti-windup: integrate only when not saturated
        integral += e * ts
    reading = plant.step(min(1.0, max(-1.0, u_p)), 1.0)
    if t > 5.0:
        worst = max(worst, abs(omega_ref - reading["state"]["omega_m_rad_s"]))
state = reading["state"]
print(f"t = {reading['t_s']:.2f} s: ω_M = {state['omega_m_rad_s']:.3f} rad/s (ω_Md = 20), "
      f"Δp = {state['dp_pa'] * 1e-5:.1f} bar; max |e_ω| after 5 s = {worst:.3f} rad/s")
