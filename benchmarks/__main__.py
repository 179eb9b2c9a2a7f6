"""Run every benchmarks/bench_*.py as its own process (so none warms another's caches).

Each script prints its own table and writes its JSON (bench_system and bench_plant_step
also a markdown table) under results/ (``make bench``; ``make clean`` removes them).
Usage: ``python -m benchmarks [NAME ...]``.
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    names = (argv if argv is not None else sys.argv[1:]) or None
    scripts = sorted(HERE.glob("bench_*.py"))
    if names:
        scripts = [s for s in scripts if s.stem in names or s.stem[6:] in names]
    failures = 0
    for script in scripts:
        print(f"== {script.stem}", flush=True)
        failures += subprocess.call([sys.executable, str(script)], cwd=HERE.parent) != 0
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
