"""The wheel ships every subpackage: ``pyproject.toml`` lists packages by hand (the top-level
folders are mapped into the namespace), so a new folder left off the list breaks ``pip install .``."""

import os
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _setuptools_cfg() -> dict:
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]


def _packages_on_disk(package_dir: dict[str, str]) -> set[str]:
    roots = {"hfplp_newton": "hfplp_newton", **package_dir}
    found = set()
    for name, folder in roots.items():
        for dirpath, _, files in os.walk(os.path.join(ROOT, folder)):
            if "__init__.py" in files:
                rel = os.path.relpath(dirpath, os.path.join(ROOT, folder))
                found.add(name if rel == "." else f"{name}.{rel.replace(os.sep, '.')}")
    return found


def test_every_package_folder_is_listed_in_pyproject():
    cfg = _setuptools_cfg()
    listed = set(cfg["packages"])
    on_disk = _packages_on_disk(cfg["package-dir"])
    assert on_disk - listed == set(), f"packages missing from pyproject.toml: {sorted(on_disk - listed)}"
    assert listed - on_disk == set(), f"pyproject.toml lists packages with no __init__.py: {sorted(listed - on_disk)}"
