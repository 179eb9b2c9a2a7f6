"""The FMI 3.0 twins' binary: never unloaded, and run by a C host without Python."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from tests.fmi3_harness import Fmu3, twins

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def fmi3_fmus(built_fmus):
    return twins(built_fmus)


def test_freeing_the_library_unloads_nothing_and_a_new_instance_steps(fmi3_fmus):
    path = fmi3_fmus["MissionSchedule"]
    unzipped = extract(str(path))
    for _ in range(2):
        fmu = Fmu3(path, "unload", unzipped)
        fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        fmu.fmu.doStep(20.0, 0.2)
        vr = fmu.variables["depth_command"].valueReference
        assert fmu.fmu.getFloat64([vr]) == [6.0]  # the default schedule's row at 20 s
        fmu.fmu.terminate()
        fmu.fmu.freeInstance()
        fmu.fmu.freeLibrary()  # dlclose: the runtime and the interpreter stay


C_HOST = r"""
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
typedef void *(*Instantiate)(const char *, const char *, const char *, bool, bool, bool, bool,
                             const uint32_t *, size_t, void *,
                             void (*)(void *, int, const char *, const char *), void *);
static void logger(void *e, int s, const char *c, const char *m) {
    (void)e; (void)c; fprintf(stderr, "[%d] %s\n", s, m);
}
int main(int argc, char **argv) {  /* library resources vr */
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    Instantiate instantiate = (Instantiate)dlsym(library, "fmi3InstantiateCoSimulation");
    int (*enter)(void *, bool, double, double, bool, double) =
        (int (*)(void *, bool, double, double, bool, double))dlsym(library,
                                                                  "fmi3EnterInitializationMode");
    int (*leave)(void *) = (int (*)(void *))dlsym(library, "fmi3ExitInitializationMode");
    int (*step)(void *, double, double, bool, bool *, bool *, bool *, double *) =
        (int (*)(void *, double, double, bool, bool *, bool *, bool *, double *))dlsym(
            library, "fmi3DoStep");
    int (*get)(void *, const uint32_t *, size_t, double *, size_t) =
        (int (*)(void *, const uint32_t *, size_t, double *, size_t))dlsym(library,
                                                                          "fmi3GetFloat64");
    void *c = instantiate("host", "", argv[2], false, true, false, false, NULL, 0, NULL,
                          logger, NULL);
    if (!c) return 3;
    uint32_t vr = 0;
    sscanf(argv[3], "%u", &vr);
    bool a, b, d;
    double last, value = 0;
    if (enter(c, false, 0, 0, false, 0) || leave(c)) return 4;
    for (int n = 0; n < 101; n++) step(c, n * 0.2, 0.2, true, &a, &b, &d, &last);
    if (get(c, &vr, 1, &value, 1)) return 5;
    printf("%.17g %.17g\n", last, value);
    return 0;
}
"""


def test_a_c_host_without_python_runs_the_fmi3_mission(fmi3_fmus, tmp_path):
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler")
    (tmp_path / "host.c").write_text(C_HOST)
    subprocess.run([compiler, "-O2", "-Wall", "-o", str(tmp_path / "host"),
                    str(tmp_path / "host.c"), "-ldl"], check=True, capture_output=True)
    path = fmi3_fmus["MissionSchedule"]
    unzipped = Path(extract(str(path), unzipdir=str(tmp_path / "fmu")))
    vr = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    environment = {k: v for k, v in os.environ.items()
                   if not k.startswith(("PYTHON", "SEASQUIRT_PYTHON", "LD_PRELOAD", "VIRTUAL"))}
    completed = subprocess.run(
        [str(tmp_path / "host"), str(unzipped / "binaries" / "x86_64-linux" /
                                     "MissionSchedule.so"),
         str(unzipped / "resources") + "/", str(vr["depth_command"])],
        capture_output=True, text=True, env=environment, timeout=120)
    assert completed.returncode == 0, completed.stderr
    last, depth = map(float, completed.stdout.split())
    assert last == pytest.approx(20.2, abs=1e-9) and depth == 6.0  # the row at 20 s


def test_reset_gives_a_fresh_slave(fmi3_fmus):
    fmu = Fmu3(fmi3_fmus["SeaSquirtPlant"], "reset")
    vr = {name: v.valueReference for name, v in fmu.variables.items()}
    inputs, depth = [vr["thrust_vertical"]], [vr["depth"]]

    def fly():
        fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        for n in range(50):
            fmu.fmu.setFloat64(inputs, [2.0])  # [lbf] down
            fmu.fmu.doStep(n * 0.2, 0.2)
        return fmu.fmu.getFloat64(depth)

    first = fly()
    fmu.fmu.reset()
    again = fly()
    assert again == first and first[0] > 5.0  # [ft] dived from the 5 ft start, both times
    fmu.fmu.terminate()
    fmu.fmu.freeInstance()
