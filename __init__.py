"""porpoise: a time-domain verifier for the pitch ride ("porpoising") of unsprung vehicles.

The repository's top-level folders install as one package (``pyproject.toml`` maps them):

- :mod:`porpoise.models`   what the vehicle is: vehicle files, the linear 2-DOF model, the
  MJCF vehicle, an independent scipy reference;
- :mod:`porpoise.roads`    what it drives on: harmonic, random (ISO 8608) and measured roads;
- :mod:`porpoise.sim`      what happens: rides of the MuJoCo vehicle, campaigns, the store;
- :mod:`porpoise.postproc` what it means: analysis, figures, studies and reports;
- :mod:`porpoise.scripts`  the command-line entry points (``porpoise-campaign`` and others);
- ``porpoise.campaigns``   the bundled campaign files (package data).

Data flows one way, models -> roads -> sim -> postproc; a lower layer never imports a higher
one (tests/test_layout.py).
"""

__all__ = ["__version__"]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("porpoise-check")
    except PackageNotFoundError:  # pragma: no cover - a bare checkout
        return "unknown"


__version__ = _version()
