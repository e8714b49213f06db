"""What a report section holds, as data: paragraphs, tables, figures; and numbers for people.

A producer of a report section (the lift-off section, the ablation, the sensitivity) returns
a :class:`Section` of blocks; :mod:`.html_report` renders it. No producer writes HTML or
fixed-width text: a table is a :class:`TableBlock` of typed cells whose :class:`Column`
says how its numbers read (:func:`format_number`), so the page can make it a real table
that scrolls inside its own box when it is wide.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "Cell",
    "Column",
    "FigureBlock",
    "Paragraph",
    "Section",
    "TableBlock",
    "anchor_of",
    "format_number",
]

#: A narrow no-break space: the SI thousands separator (11 053 kg), never broken across lines.
THOUSANDS = "\u202f"
_MINUS = "\u2212"
_SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def _group(digits: str) -> str:
    """'11053' -> '11 053' (narrow no-break spaces); four digits stay together (1475)."""
    if len(digits) <= 4:
        return digits
    head = len(digits) % 3 or 3
    return THOUSANDS.join(
        [digits[:head]] + [digits[i : i + 3] for i in range(head, len(digits), 3)]
    )


def format_number(x, fmt: str = "auto") -> str:
    """``x`` written for a reader.

    Parameters
    ----------
    x : number, bool, str or None
        None and nan read "–"; a bool "yes"/"no"; a str is returned as it is.
    fmt : str
        ``"auto"``: four significant digits without an exponent from 0.001 to 10^4
        (``1.475``, ``0.8591``, ``1140``), whole numbers with thousands grouped up to 10^9
        (``11 053``, ``1 100 000``), else ``1.55 × 10⁻⁴``;
        ``"int"``: a whole number with thousands grouped; ``"percent"``: a fraction as a
        percentage with two significant digits below 10 % (``0.042 %``, ``4.6 %``, ``41 %``);
        ``"sci"``: always ``m × 10ⁿ`` (3 digits); any other string is a format spec for
        :func:`format` (``".2f"``), thousands grouped.
    """
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return ("" if x > 0 else _MINUS) + "∞"
    if fmt == "percent":
        p = 100.0 * x
        return _plain(p, 2 if abs(p) < 10 else 3) + "\u00a0%"
    if fmt == "int":
        return _sign(x) + _group(str(round(abs(x))))
    if fmt == "sci":
        return _scientific(x, 3)
    if fmt in ("auto", "text"):  # a number in a column of words reads as "auto"
        if x == 0.0:
            return "0"
        if 1e4 <= abs(x) < 1e9:
            return _sign(x) + _group(str(round(abs(x))))
        if 1e-3 <= abs(x) < 1e4:
            return _plain(x, 4)
        return _scientific(x, 3)
    text = format(abs(x), fmt)
    whole, _, frac = text.partition(".")
    body = _group(whole) + ("." + frac if frac else "") if whole.isdigit() else text
    return (_MINUS if x < 0 and float(text) != 0 else "") + body


def _sign(x: float) -> str:
    return _MINUS if x < 0 else ""


def _plain(x: float, digits: int, max_decimals: int = 6) -> str:
    """``digits`` significant digits, no exponent, trailing zeros dropped, grouped."""
    if x == 0.0:
        return "0"
    decimals = max(0, min(max_decimals, digits - 1 - math.floor(math.log10(abs(x)))))
    text = f"{abs(x):.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    whole, _, frac = text.partition(".")
    return _sign(x) + _group(whole) + ("." + frac if frac else "")


def _scientific(x: float, digits: int) -> str:
    if x == 0.0:
        return "0"
    exp = math.floor(math.log10(abs(x)))
    mant = abs(x) / 10.0**exp
    if round(mant, digits - 1) >= 10.0:
        mant, exp = mant / 10.0, exp + 1
    m = f"{mant:.{digits - 1}f}".rstrip("0").rstrip(".")
    return f"{_sign(x)}{m}\u00a0×\u00a010{str(exp).translate(_SUPERSCRIPT)}"


def anchor_of(title: str) -> str:
    """An HTML id from a title: 'Tyre lift-off (base)' -> 'tyre-lift-off-base'."""
    slug = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")
    return slug or "section"


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text (escaped when rendered)."""

    text: str


@dataclass(frozen=True)
class Column:
    """A table column: its heading (with units) and how its numbers read.

    Attributes
    ----------
    label : str
    fmt : str
        :func:`format_number` format; ``"text"`` for a column of words (left-aligned).
    """

    label: str
    fmt: str = "auto"


@dataclass(frozen=True)
class Cell:
    """A cell with a mark: ``mark`` "out" (shaded: outside its interval or target) or ""."""

    value: object
    mark: str = ""


@dataclass(frozen=True)
class TableBlock:
    """A table of typed cells.

    Attributes
    ----------
    columns : tuple of Column
    rows : tuple of tuple
        Cells: numbers, str, bool, None or :class:`Cell`.
    caption : str
        Shown above the table.
    row_marks : tuple of str
        Per row, "" or "lift" (a tyre left the road: the row is shaded); empty for none.
    collapsed : str
        If not "", the table is folded away behind this summary line (long tables).
    """

    columns: tuple[Column, ...]
    rows: tuple[tuple, ...]
    caption: str = ""
    row_marks: tuple[str, ...] = ()
    collapsed: str = ""

    def __post_init__(self) -> None:
        n = len(self.columns)
        for i, r in enumerate(self.rows):
            if len(r) != n:
                raise ValueError(f"row {i} has {len(r)} cells; the table has {n} columns")
        if self.row_marks and len(self.row_marks) != len(self.rows):
            raise ValueError(
                f"row_marks has {len(self.row_marks)} entries for {len(self.rows)} rows"
            )


@dataclass(frozen=True)
class FigureBlock:
    """A figure (PNG, its data as CSV beside it).

    Attributes
    ----------
    caption : str
    path : Path
        The PNG; the page links its CSV files beside it.
    number : int or None
        The paper's figure number it corresponds to (Figs. 2-8), None for porpoise's own
        figures, which are named, not numbered.
    data : tuple of Path or None
        Its CSV files, exactly (:meth:`of`: those written with it); None: the CSV files
        named after it in its folder (``<stem>.csv``, ``<stem>_*.csv``), stale ones of an
        earlier run included.
    """

    caption: str
    path: Path
    number: int | None = None
    data: tuple[Path, ...] | None = None

    @staticmethod
    def named_after(png, paths) -> tuple[Path, ...]:
        """The CSV files among ``paths`` named after the PNG ``png`` (``<stem>.csv``,
        ``<stem>_<suffix>.csv``: what :func:`~porpoise.postproc.figures.save_figure` writes
        beside it), sorted."""
        stem = Path(png).stem
        return tuple(
            sorted(
                Path(p)
                for p in paths
                if Path(p).suffix == ".csv"
                and (Path(p).stem == stem or Path(p).stem.startswith(stem + "_"))
            )
        )

    @classmethod
    def of(cls, caption: str, files, number: int | None = None, data=()) -> FigureBlock:
        """The figure :func:`~porpoise.postproc.figures.save_figure` wrote (``files``: its PNG,
        then its CSV files), with ``data``: further CSV files it shows."""
        files = [Path(f) for f in files]
        return cls(caption, files[0], number, tuple(files[1:]) + tuple(Path(d) for d in data))

    @property
    def label(self) -> str:
        return f"Fig. {self.number}" if self.number is not None else ""


@dataclass(frozen=True)
class Section:
    """A titled part of the report: blocks in order, and sub-sections after them.

    Attributes
    ----------
    title : str
    blocks : tuple
        :class:`Paragraph`, :class:`TableBlock`, :class:`FigureBlock`.
    subsections : tuple of Section
    anchor : str
        Its HTML id; by default made from the title (:func:`anchor_of`).
    """

    title: str
    blocks: tuple = ()
    subsections: tuple[Section, ...] = ()
    anchor: str = field(default="")

    def __post_init__(self) -> None:
        if not self.anchor:
            object.__setattr__(self, "anchor", anchor_of(self.title))

    def figures(self) -> list[FigureBlock]:
        """Every figure of the section and its sub-sections, in order."""
        out = [b for b in self.blocks if isinstance(b, FigureBlock)]
        for s in self.subsections:
            out += s.figures()
        return out
