"""Fixtures of the FMU tests: the `hst` binary, FMUs it exports, and a
small co-simulation master on FMPy's FMU2Slave."""

import csv
import os
import pathlib
import subprocess
from ctypes import byref

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def hst_bin():
    """$HST_BIN (must exist when set, as in CI), else target/release/hst."""
    given = os.environ.get("HST_BIN")
    path = pathlib.Path(given) if given else ROOT / "target" / "release" / "hst"
    assert path.is_file(), f"no hst binary at {path} (cargo build --release)"
    # absolute: the tests run it from other folders
    return str(path.resolve())


@pytest.fixture(scope="session")
def export(hst_bin, tmp_path_factory):
    """export(part, scenario, *sets) -> path of the FMU `hst fmu` wrote
    (cached per arguments)."""
    folder = tmp_path_factory.mktemp("fmus")
    made = {}

    def make(part, scenario, *sets):
        key = (part, scenario, sets)
        if key not in made:
            out = folder / f"{part}-{pathlib.Path(scenario).stem}-{len(made)}.fmu"
            cmd = [hst_bin, "fmu", "--part", part, "--scenario", scenario, "--out", str(out)]
            for s in sets:
                cmd += ["--set", s]
            subprocess.run(cmd, check=True, capture_output=True)
            made[key] = out
        return made[key]

    return make


@pytest.fixture(scope="session")
def hst_trace(hst_bin, tmp_path_factory):
    """hst_trace(scenario, *sets) -> dict of the columns of `hst run`'s trace.csv."""
    folder = tmp_path_factory.mktemp("runs")
    done = []

    def run(scenario, *sets):
        out = folder / f"{pathlib.Path(scenario).stem}-{len(done)}"
        done.append(out)
        cmd = [hst_bin, "run", scenario, "--out", str(out)]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(out / "trace.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        return {name: [float(r[i]) for r in body] for i, name in enumerate(header)}

    return run


class Slave:
    """One FMU instance through FMPy, its variables by name, its log kept."""

    def __init__(self, path, name="instance"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
            fmi2CallbackAllocateMemoryTYPE,
        )
        from fmpy.fmi1 import calloc, free

        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = []

        def logger(env, instance, status, category, message):
            self.log.append((status, message.decode("utf-8", "replace")))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.callbacks)
        self.closed = False

    def init(self, **start):
        self.fmu.setupExperiment(startTime=0.0)
        self.set(**start)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def vr(self, name):
        return self.vars[name].valueReference

    def get(self, *names):
        out = []
        for n in names:
            v = self.vars[n]
            if v.type == "Real":
                out.append(self.fmu.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                out.append(self.fmu.getInteger([v.valueReference])[0])
            else:
                out.append(self.fmu.getBoolean([v.valueReference])[0])
        return out

    def set(self, **values):
        for n, x in values.items():
            v = self.vars[n]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(x)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(x)])
            else:
                self.fmu.setBoolean([v.valueReference], [bool(x)])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        self.closed = True


@pytest.fixture
def slave():
    made = []

    def open_(path, name="instance"):
        s = Slave(path, name)
        made.append(s)
        return s

    yield open_
    for s in made:
        if not s.closed:
            s.fmu.freeInstance()
