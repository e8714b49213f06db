"""What the command-line scripts share: a bad value is one line and exit status 2.

A bad value on the command line, or in a file the command line names, is the user's to fix:
the script prints one line, ``prog: error: argument --option: <value> ...; allowed: ...``,
and exits with status 2, before any ride. Anything else is a bug and keeps its traceback.

- :class:`ArgumentParser`: argparse whose own errors (unknown option, not a number, bad
  choice) are that one line, without the usage block.
- :func:`positive`, :func:`at_least`: argparse types for finite numbers in a range.
- :func:`refuse_bad_values`: turns the library's validation errors raised inside a ``with``
  block into that one line, naming the option each value came from.
- :func:`check_output_file`, :func:`check_output_dir`: an output path that cannot be written
  is refused at once, not after the rides.
- :func:`one_line_warnings`: the library's warnings about questionable settings (a coarse
  step, a resource) print as ``prog: warning: ...``, one line each, and never stop a run.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import warnings
from contextlib import contextmanager
from pathlib import Path

from porpoise.models import VehicleFileError
from porpoise.roads import RoadFileError
from porpoise.sim import CampaignConfigError

__all__ = [
    "ArgumentParser",
    "at_least",
    "check_output_dir",
    "check_output_file",
    "is_validation_error",
    "one_line_warnings",
    "positive",
    "refuse_bad_values",
]

#: Errors of a file the user named: always the user's to fix.
FILE_ERRORS = (VehicleFileError, RoadFileError, CampaignConfigError)


def _one_line(text: object) -> str:
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors: ``prog: error: message``, exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def positive(unit: str):
    """argparse type: a finite number > 0, in ``unit`` (named in the message)."""

    def parse(text: str) -> float:
        value = _number(text)
        if not (math.isfinite(value) and value > 0.0):
            what = "is not allowed" if math.isnan(value) else "is out of range"
            raise argparse.ArgumentTypeError(
                f"{text!r} {what}; allowed: a finite number > 0 {unit}".rstrip()
            )
        return value

    return parse


def non_negative(unit: str):
    """argparse type: a finite number >= 0, in ``unit`` (named in the message)."""

    def parse(text: str) -> float:
        value = _number(text)
        if not (math.isfinite(value) and value >= 0.0):
            what = "is not allowed" if math.isnan(value) else "is out of range"
            raise argparse.ArgumentTypeError(
                f"{text!r} {what}; allowed: a finite number >= 0 {unit}".rstrip()
            )
        return value

    return parse


def at_least(lo: int):
    """argparse type: a whole number >= ``lo``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not allowed; allowed: a whole number >= {lo}"
            ) from None
        if value < lo:
            raise argparse.ArgumentTypeError(
                f"{text!r} is out of range; allowed: a whole number >= {lo}"
            )
        return value

    return parse


def is_validation_error(exc: BaseException) -> bool:
    """True if ``exc`` is the library refusing a value, False if it is a bug.

    The library refuses values with the file errors (:data:`FILE_ERRORS`) and, in the
    parameter dataclasses, with ``ValueError``/``TypeError`` raised while they validate
    themselves (``__post_init__``, which names the field, its value and the allowed range).
    A ``ValueError`` from anywhere else is not a message written for the user.
    """
    if isinstance(exc, FILE_ERRORS):
        return True
    if not isinstance(exc, ValueError | TypeError):
        return False
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_name == "__post_init__":
            return True
        tb = tb.tb_next
    return False


@contextmanager
def refuse_bad_values(parser: argparse.ArgumentParser, option: str | None = None, **fields: str):
    """Report the library's validation errors raised inside as one line, exit status 2.

    Parameters
    ----------
    parser : ArgumentParser
        Whose :meth:`~argparse.ArgumentParser.error` reports.
    option : str, optional
        The option the values inside came from (``"--vehicle"``).
    **fields : str
        For a dataclass built from several options: field name -> option
        (``output_rate_hz="--output-rate"``); a message starting with the field names that
        option.
    """
    try:
        yield
    except (ValueError, TypeError) as exc:
        if not is_validation_error(exc):
            raise
        message = _one_line(exc)
        name = fields.get(message.split(" ", 1)[0], option)
        parser.error(f"argument {name}: {message}" if name else message)


def _probe(parser, option: str, path: Path, folder: Path) -> None:
    """Refuse ``path`` unless a new file can be created in ``folder``."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        parser.error(
            f"argument {option}: {str(path)!r} cannot be written ({exc.strerror} in "
            f"{str(folder)!r}); allowed: a path in a folder you can write to"
        )


def check_output_file(parser: argparse.ArgumentParser, option: str, path: Path) -> None:
    """Refuse an output file at once unless its folder exists and takes a new file."""
    folder = path.parent
    if path.is_dir():
        parser.error(f"argument {option}: {str(path)!r} is a folder; allowed: a file path")
    if not folder.is_dir():
        parser.error(
            f"argument {option}: {str(path)!r}: {str(folder)!r} is not an existing folder; "
            "allowed: a file in an existing folder"
        )
    _probe(parser, option, path, folder)


def check_output_dir(parser: argparse.ArgumentParser, option: str, path: Path) -> None:
    """Refuse an output folder at once unless it, or the nearest folder above it that
    exists (where it will be created), takes a new file. Creates nothing."""
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        parser.error(
            f"argument {option}: {str(path)!r}: {str(existing)!r} is a file; allowed: a "
            "folder, existing or to be created"
        )
    _probe(parser, option, path, existing)


@contextmanager
def one_line_warnings(parser: argparse.ArgumentParser):
    """Inside, a warning prints as one line ``prog: warning: message`` on stderr (no source
    line); the warning filters are left as they are."""

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"{parser.prog}: warning: {_one_line(message)}", file=file or sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield
