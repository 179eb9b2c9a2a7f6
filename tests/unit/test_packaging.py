"""Every Python package of the source tree is one pyproject.toml installs."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_every_package_folder_is_listed_for_installation():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = set()
    for name, folder in config["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            parts = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((name,) + parts))
    # a folder left out installs without its modules: an FMU built from the
    # installed package then cannot import them (the estimator's parts once)
    assert found - listed == set(), sorted(found - listed)
    assert listed - found == set(), sorted(listed - found)
