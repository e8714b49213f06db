"""What a non-editable install gets: every package folder, its data files, no bare imports.

``.ci/run`` installs the wheel into a fresh venv and runs the console scripts from an empty
folder; these checks catch the same faults in the suite, in milliseconds: a new subpackage
missing from ``[tool.setuptools] packages`` (its modules would be absent from the wheel), a
data file no package-data pattern ships, or an ``import models`` that only works from the
repository (and picks up any ``models.py`` in the working directory).
"""

import ast
import fnmatch
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
TOP_LEVEL = ("models", "roads", "sim", "postproc", "scripts", "campaigns")


def _package_folders() -> dict[str, Path]:
    """porpoise.<dotted name> -> folder, for every folder with an __init__.py."""
    found = {"porpoise": ROOT}
    for top in TOP_LEVEL:
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT)
            found[".".join(("porpoise", *rel.parts))] = init.parent
    return found


def test_every_package_folder_is_installed():
    assert set(SETUPTOOLS["packages"]) == set(_package_folders())
    assert SETUPTOOLS["package-dir"] == {"porpoise": "."}


def test_data_files_are_package_data():
    # Every TOML under an installed package (vehicles, campaigns) is shipped.
    data = SETUPTOOLS["package-data"]
    for name, folder in _package_folders().items():
        if name == "porpoise":
            continue
        for path in folder.rglob("*.toml"):
            rel = path.relative_to(folder).as_posix()
            assert any(fnmatch.fnmatch(rel, pat) for pat in data.get(name, [])), path


def test_no_bare_imports_of_the_top_level_folders():
    bad = []
    folders = [f for n, f in _package_folders().items() if n != "porpoise"]
    for folder in [*folders, ROOT / "benchmarks", ROOT / "tests"]:
        for path in folder.glob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    modules = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    modules = [node.module or ""]
                else:
                    continue
                bad += [f"{path}:{node.lineno}" for m in modules if m.split(".")[0] in TOP_LEVEL]
    assert not bad, bad
