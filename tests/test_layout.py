"""Data flows one way, and packages meet only at their faces.

models -> roads -> sim -> postproc (-> scripts): a module never imports a package above its
own, and when it imports another porpoise package it does so through that package's face
(``from porpoise.models import transmittance``, not ``porpoise.models.linear``), a name the
face lists in ``__all__``. Modules are parsed with ``ast``, nothing is run. postproc's rooms
have their own rules (tests/test_postproc_layout.py); scripts may reach postproc's rooms
through their faces.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ORDER = ("models", "roads", "sim", "postproc", "scripts")
# Faces a package may import from, besides the faces of the packages below it.
EXTRA_FACES = {"scripts": ("porpoise.postproc.studies",)}


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _imports(path: Path):
    """(absolute module, names, line) of every porpoise import, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    parts = ("porpoise", *path.relative_to(ROOT).with_suffix("").parts)
    package = parts[:-1] if path.name != "__init__.py" else parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ((node.module,) if node.module else ()))
            else:
                module = node.module or ""
            if module.startswith("porpoise"):
                yield module, [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("porpoise"):
                    yield a.name, [], node.lineno


@pytest.mark.parametrize("package", ORDER)
def test_lower_layers_never_import_higher_ones(package):
    above = ORDER[ORDER.index(package) + 1 :]
    bad = [
        f"{path.relative_to(ROOT)}:{line}: imports {module}"
        for path in _modules(package)
        for module, _, line in _imports(path)
        if module.split(".")[1:2] and module.split(".")[1] in above
    ]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", ORDER)
def test_other_packages_only_through_their_faces(package):
    below = ORDER[: ORDER.index(package)]
    faces = {f"porpoise.{p}" for p in below} | set(EXTRA_FACES.get(package, ()))
    bad = []
    for path in _modules(package):
        for module, names, line in _imports(path):
            top = module.split(".")[1] if module.count(".") else ""
            if top == package or not top:
                continue  # inside the package (relative or absolute)
            where = f"{path.relative_to(ROOT)}:{line}"
            if module not in faces:
                bad.append(f"{where}: imports {module}; allowed: a face of {sorted(faces)}")
                continue
            face = importlib.import_module(module)
            for name in names:
                if name not in face.__all__:
                    bad.append(f"{where}: {name} is not in {module}.__all__")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", ["porpoise", *(f"porpoise.{p}" for p in ORDER)])
def test_every_face_name_exists(package):
    face = importlib.import_module(package)
    missing = [n for n in face.__all__ if not hasattr(face, n)]
    assert not missing and len(set(face.__all__)) == len(face.__all__)
