"""Runs shared by several test modules: each documented command that costs seconds runs once.

- :func:`quick_campaign`: ``python scripts/run_campaign.py --quick`` as a real subprocess,
  from an empty folder that holds decoy ``models.py``, ``sim.py``, ``roads.py`` and
  ``postproc.py`` on ``PYTHONPATH`` (an installed porpoise must import only its own
  ``porpoise.*`` modules).
- :func:`documented_linear_study`: docs/linear_study.md's
  ``python scripts/linear_study.py --vehicle base --vehicle my/truck.toml --out out/mine``
  in its ``--quick`` form, ``my/truck.toml`` a copy of the bundled v1 file.
"""

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DECOYS = ("models", "sim", "roads", "postproc")


def decoy_folder(path: Path) -> Path:
    """``path`` with a module of each folder name that exits if anything imports it."""
    path.mkdir(parents=True, exist_ok=True)
    for name in DECOYS:
        (path / f"{name}.py").write_text(f'raise SystemExit("wrong {name} imported")\n')
    return path


def run_script(script: str, args: list[str], cwd: Path, timeout_s: float = 300.0):
    """``python <ROOT>/<script> args`` in ``cwd``, with ``cwd`` first on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=str(cwd))
    return subprocess.run(
        [sys.executable, str(ROOT / script), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )


@pytest.fixture(scope="session")
def quick_campaign(tmp_path_factory):
    """(out folder, completed process) of the --quick campaign (about 10 s)."""
    cwd = decoy_folder(tmp_path_factory.mktemp("campaign_cwd"))
    out = cwd / "out"
    proc = run_script(
        "scripts/run_campaign.py", ["--quick", "--out", str(out), "--workers", "2"], cwd
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc


@pytest.fixture(scope="session")
def documented_linear_study(tmp_path_factory):
    """Output folder of the linear study of base and my/truck.toml (= v1), --quick."""
    from porpoise.scripts import linear_study

    cwd = tmp_path_factory.mktemp("linear_study_cwd")
    (cwd / "my").mkdir()
    shutil.copy(ROOT / "models" / "vehicles" / "v1.toml", cwd / "my" / "truck.toml")
    argv = ["--vehicle", "base", "--vehicle", "my/truck.toml", "--out", "out/mine", "--quick"]
    with contextlib.chdir(cwd):
        assert linear_study.main(argv) == 0
    return cwd / "out" / "mine"
