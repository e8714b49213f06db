"""postproc keeps one job per room, and packages meet only at their faces.

Every module under ``postproc/`` is parsed with ``ast`` (nothing is run) and its imports,
resolved to absolute module names, are checked against the rooms' rules:

1. ``postproc/analysis`` computes: it imports only porpoise.models, porpoise.roads, its own
   room, numpy, scipy and the standard library (no sim, no figures, no studies, no
   matplotlib, no h5py).
2. ``postproc/figures`` draws: porpoise.models, porpoise.roads, the analysis face, its own
   room, numpy, matplotlib and the standard library; never pyplot, never ``matplotlib.use``.
3. Another porpoise package is imported through its face (``from porpoise.models import
   transmittance``, not ``from porpoise.models.linear import ...``), a name the face lists in
   ``__all__`` and not a module; another postproc room through the room's face likewise.
   Only ``postproc/studies`` imports porpoise.sim.
4. Every name a face re-exports exists; a postproc face names each in its catalogue
   docstring; every postproc room is installed (pyproject.toml ``packages``).
"""

from __future__ import annotations

import ast
import importlib
import sys
import tomllib
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
POSTPROC = ROOT / "postproc"
ROOMS = ("analysis", "figures", "studies")
# Other porpoise packages a postproc module may reach, each only through its face.
FACES = ("porpoise.models", "porpoise.roads", "porpoise.sim")
STDLIB = set(sys.stdlib_module_names) | {"__future__"}

# What each room may import: porpoise packages (faces or rooms) and third-party top modules.
ALLOWED = {
    "analysis": (
        {"porpoise.models", "porpoise.roads", "porpoise.postproc.analysis"},
        {"numpy", "scipy"},
    ),
    "figures": (
        {
            "porpoise.models",
            "porpoise.roads",
            "porpoise.postproc.analysis",
            "porpoise.postproc.figures",
        },
        {"numpy", "matplotlib"},
    ),
    "studies": (
        {
            "porpoise.models",
            "porpoise.roads",
            "porpoise.sim",
            "porpoise.postproc.analysis",
            "porpoise.postproc.figures",
            "porpoise.postproc.studies",
        },
        {"numpy", "scipy", "h5py"},
    ),
}


def _modules() -> list[Path]:
    return sorted(POSTPROC.rglob("*.py"))


def _package_of(path: Path) -> str:
    """Dotted package of a module file: postproc/figures/linear.py -> porpoise.postproc.figures."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(("porpoise", *parts[:-1]))


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(absolute module, imported names, line) of every import in ``path``, nested ones too."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _package_of(path)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            names = [a.name for a in node.names]
            # "from package import submodule" imports the submodule itself.
            subs = [n for n in names if _is_submodule(module, n)]
            out += [(f"{module}.{n}", [], node.lineno) for n in subs]
            if len(subs) < len(names):
                out.append((module, [n for n in names if n not in subs], node.lineno))
    return out


def _is_submodule(module: str, name: str) -> bool:
    parts = module.split(".")
    if parts[0] != "porpoise":
        return False
    folder = ROOT.joinpath(*parts[1:])
    return (folder / f"{name}.py").is_file() or (folder / name / "__init__.py").is_file()


def _room(path: Path) -> str | None:
    parts = path.relative_to(POSTPROC).parts
    return parts[0] if len(parts) > 1 else None


def _owner(module: str) -> str:
    """The face or room an absolute porpoise module belongs to (porpoise.postproc.x.y -> room x)."""
    parts = module.split(".")
    if parts[:2] == ["porpoise", "postproc"] and len(parts) > 2:
        return ".".join(parts[:3])
    return ".".join(parts[:2])


def _face_all(face: str) -> set[str]:
    return set(importlib.import_module(face).__all__)


def test_every_postproc_module_lives_in_a_room():
    stray = [
        p.relative_to(ROOT).as_posix()
        for p in _modules()
        if _room(p) is None and p.name != "__init__.py"
    ]
    assert not stray, f"modules outside analysis/, figures/, studies/: {stray}"
    assert {p.parent.name for p in _modules() if p.parent != POSTPROC} == set(ROOMS)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_imports_follow_the_rooms(path):
    room = _room(path)
    problems = []
    for module, names, line in _imports(path):
        where = f"{path.relative_to(ROOT)}:{line}: import of {module}"
        top = module.split(".")[0]
        if top != "porpoise":
            if top in STDLIB:
                continue
            if room is None:
                problems.append(f"{where}: the postproc face imports only its rooms")
            elif top not in ALLOWED[room][1]:
                problems.append(f"{where}: {room} may use {sorted(ALLOWED[room][1])} only")
            if module in ("matplotlib.pyplot", "pylab") or (
                module == "matplotlib" and {"pyplot", "use"} & set(names)
            ):
                problems.append(f"{where}: no pyplot or backend selection in postproc")
            continue
        owner = _owner(module)
        if room is None:  # postproc/__init__.py: re-exports the analysis face, nothing else
            if owner != "porpoise.postproc.analysis":
                problems.append(f"{where}: the postproc face re-exports analysis only")
            continue
        if owner not in ALLOWED[room][0]:
            problems.append(f"{where}: {room} may import {sorted(ALLOWED[room][0])} only")
            continue
        if owner == f"porpoise.postproc.{room}":
            continue  # a sibling module of the same room
        if module != owner:
            problems.append(f"{where}: go through the face, from {owner} import ...")
            continue
        face = importlib.import_module(owner)
        for name in names:
            if name not in face.__all__:
                problems.append(f"{where}: {name} is not in {owner}.__all__")
            elif isinstance(getattr(face, name), types.ModuleType):
                problems.append(f"{where}: {name} is a module; import the names it holds")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", sorted((POSTPROC / "figures").glob("*.py")), ids=lambda p: p.name)
def test_figures_never_select_a_backend(path):
    calls = [
        node.lineno
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "use"
        and isinstance(node.func.value, ast.Name)
        and node.func.value.id in ("matplotlib", "mpl")
    ]
    assert not calls, f"{path.name}: matplotlib.use at lines {calls}"


FACE_PACKAGES = [
    *FACES,
    "porpoise.postproc",
    *(f"porpoise.postproc.{r}" for r in ROOMS),
]


@pytest.mark.parametrize("face", FACE_PACKAGES)
def test_every_reexported_name_exists(face):
    module = importlib.import_module(face)
    names = list(module.__all__)
    assert len(names) == len(set(names)), f"{face}.__all__ repeats a name"
    missing = [n for n in names if not hasattr(module, n)]
    assert not missing, f"{face}.__all__ lists {missing}, which it does not hold"


@pytest.mark.parametrize("face", [f"porpoise.postproc.{r}" for r in ROOMS])
def test_room_faces_are_catalogues(face):
    module = importlib.import_module(face)
    unlisted = [n for n in module.__all__ if n not in module.__doc__]
    assert not unlisted, f"{face}: the docstring catalogue does not name {unlisted}"


def test_postproc_face_is_the_analysis_face():
    import porpoise.postproc as postproc

    assert set(postproc.__all__) == _face_all("porpoise.postproc.analysis")


def test_every_room_is_installed():
    packages = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"
    ]
    rooms = {f"porpoise.postproc.{p.parent.name}" for p in POSTPROC.glob("*/__init__.py")}
    assert rooms <= set(packages), f"not in pyproject.toml packages: {rooms - set(packages)}"


def test_importing_postproc_loads_neither_matplotlib_nor_sim():
    import subprocess

    code = (
        "import sys, porpoise.postproc; "
        "print(sorted(m for m in ('matplotlib', 'porpoise.sim', 'h5py') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]", out


def test_scripts_import_no_analysis_module_and_the_post_pool_preloads_them():
    # scipy's signal, stats, interpolate, optimize and integrate took 1.3 s of the 2.5 s a
    # bad argument or --help cost (the analyses import them where they use them); a post
    # pool imports them before it forks, so its workers do not import them each.
    import subprocess

    from porpoise.postproc.studies.parallel import ANALYSIS_MODULES

    code = (
        "import sys\n"
        "import porpoise.scripts.run_campaign, porpoise.scripts.ride\n"
        "import porpoise.scripts.linear_study, porpoise.scripts.sensitivity\n"
        f"names = {ANALYSIS_MODULES!r}\n"
        "print(sorted(m for m in names if m in sys.modules))\n"
        "from porpoise.postproc.studies.parallel import post_pool\n"
        "with post_pool(2):\n"
        "    print(sorted(m for m in names if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out == ["[]", str(sorted(ANALYSIS_MODULES))], out
