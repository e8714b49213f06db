"""What every figure module shares: a figure with the numbers it draws, written as PNG + CSV.

A figure function returns a :class:`DataFigure`; :func:`save_figure` writes ``<stem>.png``
and each of its tables as ``<stem><suffix>.csv`` beside it. ``stem`` is a path without
suffix (vehicle names may hold dots, so no ``with_suffix``).

Rendering a PNG is most of a figure's cost. Inside :func:`rendering_with` the PNG is handed
to the given callable instead (the figure pickled: matplotlib figures pickle whole), so
that a pool of worker processes renders while the caller goes on (the report,
:mod:`porpoise.postproc.studies.parallel`); :func:`render_png` is what a worker runs.
"""

from __future__ import annotations

import csv
import pickle
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "DataFigure",
    "Table",
    "panel_grid",
    "render_png",
    "rendering_with",
    "save_figure",
    "wheelbase_lines",
    "write_table",
]


@dataclass(frozen=True)
class Table:
    """The numbers behind a figure, one CSV file.

    Attributes
    ----------
    header : tuple of str
        Column names (they carry the units).
    rows : tuple of tuple
        Cells; floats are written with ``float_format``, anything else as ``str``.
    float_format : str
        Format spec of a float cell, e.g. ``".9g"``.
    suffix : str
        File name part after the figure's stem ("" -> ``<stem>.csv``).
    """

    header: tuple[str, ...]
    rows: tuple[tuple, ...]
    float_format: str = ".9g"
    suffix: str = ""

    @classmethod
    def from_columns(cls, header, columns, float_format: str = ".10g", suffix: str = "") -> Table:
        """A table of equal-length numeric columns (each converted to float)."""
        data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
        return cls(tuple(header), tuple(tuple(r) for r in data.tolist()), float_format, suffix)


@dataclass(frozen=True)
class DataFigure:
    """A drawn figure and the tables of what it shows.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        Laid out at its own dpi (matplotlib's default, 100: text and tick spacing as drawn).
    tables : tuple of Table
    dpi : float
        Resolution of the PNG [dots per inch].
    """

    figure: Figure
    tables: tuple[Table, ...] = ()
    dpi: float = 100.0


def panel_grid(n: int, panel_in: tuple[float, float], **subplots) -> tuple:
    """A figure of ``n`` panels in rows of at most four, and its axes.

    Parameters
    ----------
    n : int
        Panels wanted; the unused cells of the last row are hidden.
    panel_in : (float, float)
        Width and height of one panel [inch].
    **subplots
        Passed to :meth:`Figure.subplots` (``sharex``, ``sharey``).

    Returns
    -------
    fig : Figure
    axes : (nrow, ncol) ndarray of Axes
    """
    ncol = min(4, n)
    nrow = -(-n // ncol)
    fig = Figure(figsize=(panel_in[0] * ncol, panel_in[1] * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False, **subplots)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


def write_table(table: Table, path: Path) -> Path:
    """Write ``table`` as CSV to ``path`` and return it."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(table.header)
        for r in table.rows:
            w.writerow([format(x, table.float_format) if isinstance(x, float) else x for x in r])
    return path


_RENDER: list = [None]  # the callable of the innermost rendering_with, or None


@contextmanager
def rendering_with(submit):
    """Within the block, :func:`save_figure` calls ``submit(figure_bytes, png_path, dpi)``
    (the figure pickled) instead of rendering the PNG itself; ``submit`` must see it
    rendered (:func:`render_png`) before the caller relies on the file."""
    previous = _RENDER[0]
    _RENDER[0] = submit
    try:
        yield
    finally:
        _RENDER[0] = previous


def render_png(figure_bytes: bytes, png: str, dpi: float) -> str:
    """Render a pickled figure to ``png`` (what a worker of :func:`rendering_with` runs)."""
    pickle.loads(figure_bytes).savefig(png, dpi=dpi)
    return png


def save_figure(drawn: DataFigure, stem: Path) -> list[Path]:
    """Write ``<stem>.png`` and each table as ``<stem><suffix>.csv``; return the paths, PNG
    first (inside :func:`rendering_with`, the PNG is rendered by its callable)."""
    stem = Path(stem)
    png = stem.with_name(stem.name + ".png")
    if _RENDER[0] is None:
        drawn.figure.savefig(png, dpi=drawn.dpi)
    else:
        _RENDER[0](pickle.dumps(drawn.figure), str(png), drawn.dpi)
    return [png] + [
        write_table(t, stem.with_name(stem.name + t.suffix + ".csv")) for t in drawn.tables
    ]


def wheelbase_lines(ax, wheelbase_m: float, exact: bool, f_max_hz: float, v_min_m_s: float):
    """The lines f = nV/(a+b), i.e. V = f (a+b)/n, on a (frequency, speed) map, named for what
    they are: "wheelbase zeros" where |T| vanishes on them (``exact``, a symmetric vehicle),
    "wheelbase filter" where the vehicle's asymmetry leaves pitch there
    (:func:`~porpoise.postproc.analysis.wheelbase_zeros_are_exact`)."""
    name = "wheelbase zeros" if exact else "wheelbase filter"
    f = np.array([0.0, f_max_hz])
    n_max = min(int(f_max_hz * wheelbase_m / v_min_m_s), 12)  # the first dozen that reach v_min
    for n in range(1, n_max + 1):
        label = f"{name} f = nV/(a+b)" if n == 1 else None
        ax.plot(f, f * wheelbase_m / n, color="w", lw=0.6, ls="--", alpha=0.8, label=label)
