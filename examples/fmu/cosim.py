"""The plant FMU and the controller FMU of a scenario, connected by equal
names and co-simulated by a small master on FMPy at the controller's sample
time; compared with `hst run` of the same scenario, and optionally plotted.

    pip install fmpy [matplotlib]
    cargo build --release
    python examples/fmu/cosim.py [SCENARIO] [--plot out.png]

The master does what any co-simulation master does with these FMUs: at each
communication point it copies the plant's readings (p_a_pa, p_b_pa,
encoder_count, alpha_p, alpha_m, pump_speed_rad_s) to the controller's
inputs of the same names, reads u_p, u_m (the controller's direct
feedthrough), sets them on the plant, and steps both by T_s.
"""

import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[2]
HST = os.environ.get("HST_BIN", str(ROOT / "target" / "release" / "hst"))
READINGS = ["p_a_pa", "p_b_pa", "encoder_count", "alpha_p", "alpha_m", "pump_speed_rad_s"]


class Fmu:
    """One instance, its variables by name."""

    def __init__(self, path, name):
        md = read_model_description(path)
        self.vars = {v.name: v for v in md.modelVariables}
        self.step_s = float(md.defaultExperiment.stepSize)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def get(self, names):
        reals = [self.vars[n].valueReference for n in names if self.vars[n].type == "Real"]
        ints = [self.vars[n].valueReference for n in names if self.vars[n].type == "Integer"]
        values = dict(zip(reals, self.fmu.getReal(reals))) if reals else {}
        values.update(zip(ints, self.fmu.getInteger(ints)) if ints else {})
        return [values[self.vars[n].valueReference] for n in names]

    def set(self, names, values):
        for n, x in zip(names, values):
            v = self.vars[n]
            if v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(x)])
            else:
                self.fmu.setReal([v.valueReference], [float(x)])


def main():
    args = sys.argv[1:]
    plot = None
    if "--plot" in args:
        i = args.index("--plot")
        plot = args[i + 1]
        del args[i:i + 2]
    scenario = args[0] if args else "paper"
    work = pathlib.Path(tempfile.mkdtemp())
    for part in ["plant", "controller"]:
        subprocess.run([HST, "fmu", "--part", part, "--scenario", scenario,
                        "--out", str(work / f"{part}.fmu")], check=True, capture_output=True)
    subprocess.run([HST, "run", scenario, "--out", str(work / "run")], check=True, capture_output=True)
    with open(work / "run" / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))

    plant = Fmu(str(work / "plant.fmu"), "plant")
    ctrl = Fmu(str(work / "controller.fmu"), "controller")
    h, n = ctrl.step_s, len(rows) - 1
    t_s, omega, dp, omega_ref, dp_ref = [], [], [], [], []
    start = time.perf_counter()
    for k in range(n + 1):
        ctrl.set(READINGS, plant.get(READINGS))
        u = ctrl.get(["u_p", "u_m"])
        w, p = plant.get(["omega_rad_s", "dp_bar"])
        wr, pr = ctrl.get(["omega_ref_rad_s", "dp_ref_bar"])
        t_s.append(k * h), omega.append(w), dp.append(p), omega_ref.append(wr), dp_ref.append(pr)
        if k < n:
            plant.set(["u_p", "u_m"], u)
            plant.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            ctrl.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    elapsed = time.perf_counter() - start
    for f in (plant, ctrl):
        f.fmu.terminate()
        f.fmu.freeInstance()

    worst = max(
        max(abs(a - float(r[c])) / max(abs(float(r[c])), 1e-6) for a, r in zip(series, rows))
        for c, series in [("omega_rad_s", omega), ("dp_bar", dp)]
    )
    print(f"{scenario}: {n} steps of {h} s co-simulated in {elapsed:.2f} s "
          f"(FMPy master, plant + controller FMU)")
    print(f"largest relative difference from hst run (omega_rad_s, dp_bar): {worst:.1e}")
    print(f"final: omega {omega[-1]:.4f} rad/s, dp {dp[-1]:.4f} bar")

    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
        a.plot(t_s, omega_ref, "k--", lw=1, label="ω_Md (controller FMU)")
        a.plot(t_s, omega, lw=1.2, label="ω_M (plant FMU)")
        a.set_ylabel("motor speed [rad/s]")
        a.legend(loc="lower right")
        b.plot(t_s, dp_ref, "k--", lw=1, label="Δp_d (controller FMU)")
        b.plot(t_s, dp, lw=1.2, label="Δp (plant FMU)")
        b.set_ylabel("Δp [bar]")
        b.set_xlabel("t [s]")
        b.legend(loc="upper right")
        fig.suptitle(f"hst plant FMU + controller FMU co-simulated by FMPy: {scenario}")
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
        print(f"wrote {plot}")


if __name__ == "__main__":
    main()
