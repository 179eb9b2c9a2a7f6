"""A tiny FMU built from a throw-away source tree, for tests of the build and the master."""

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE_LAW = '''\
"""Probe law: y = GAIN * u."""
GAIN = {gain}  # [-] the constant that differs between variants
FAIL_AFTER = {fail_after}  # [s] step() raises after this time (None: never)
'''

PROBE_SLAVE = '''\
"""A probe FMU: samples u at each doStep, outputs GAIN * u until the next one."""
from ..common.fmi import SlaveBase
from ..common.parameters import Parameter
from . import law


class ProbeSlave(SlaveBase):
    description = "Probe FMU for the build and master tests"
    parameters = (Parameter("offset", 0.0, "Added to the output", unit="ft",
                            bounds=(-100.0, 100.0)),)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_input("u", 0.0, "ft", "Probe input", bounds=(-1000.0, 1000.0))
        self.add_output("y", 0.0, "ft", "GAIN times the input sampled at the last doStep")
        self.add_output("gain", 0.0, "", "The GAIN constant this FMU's own code carries")

    def initialize(self):
        self.gain = law.GAIN

    def step(self, current_time, step_size):
        if law.FAIL_AFTER is not None and current_time > law.FAIL_AFTER:
            raise RuntimeError(f"probe failure injected at t = {current_time}")
        self.y = law.GAIN * self.u + self.offset
'''


def source_tree(source: Path, package: str) -> Path:
    """An FMU source folder ``source`` holding the project's ``common`` and an empty ``package``.

    Returns the package's folder, for the caller to write its slave and ``fmus.toml`` into.
    """
    shutil.copytree(ROOT / "fmus" / "common", source / "common",
                    ignore=shutil.ignore_patterns("__pycache__"))
    folder = source / package
    folder.mkdir(parents=True)
    (source / "__init__.py").write_text("")
    (folder / "__init__.py").write_text("")
    return folder


def build_probe(tmp: Path, gain: float = 1.0, fail_after=None) -> Path:
    """Build a Probe FMU whose law is ``y = gain * u + offset``; return its path."""
    tag = f"g{gain:g}_f{fail_after}"
    source = tmp / f"src_{tag}" / "fmus"
    probe = source_tree(source, "probe")
    (probe / "law.py").write_text(PROBE_LAW.format(gain=gain, fail_after=fail_after))
    (probe / "slave.py").write_text(PROBE_SLAVE)
    (probe / "fmus.toml").write_text(textwrap.dedent('''\
        [[fmu]]
        model_name = "Probe"
        slave = "probe.slave:ProbeSlave"
        packages = ["common", "probe"]
        '''))
    return build_in_subprocess(dest_dir=tmp / f"out_{tag}", source_dir=source)["Probe"]


def build_in_subprocess(dest_dir: Path, source_dir: Path) -> dict:
    """build_fmus.build_all in a child process.

    pythonfmu's builder imports and instantiates each slave class in the
    building process; building in the test process would leave those modules
    behind in the interpreter that then loads the FMUs.
    """
    code = ("import sys, json; sys.path.insert(0, sys.argv[1]); import build_fmus; "
            "from pathlib import Path; "
            "print(json.dumps({k: str(v) for k, v in build_fmus.build_all("
            "dest_dir=Path(sys.argv[2]), source_dir=Path(sys.argv[3])).items()}))")
    output = subprocess.run([sys.executable, "-c", code, str(ROOT), str(dest_dir), str(source_dir)],
                            check=True, capture_output=True, text=True).stdout
    return {k: Path(v) for k, v in json.loads(output.strip().splitlines()[-1]).items()}
