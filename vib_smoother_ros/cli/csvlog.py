"""Command logs as CSV (``t, linear.x, ..., angular.z[, cable_length]``), read strictly, streamed.

A log is read twice: :func:`scan` checks every row before anything is written (so a bad file
leaves no output) and :func:`rows` streams the checked rows; neither holds the file in memory.
Every problem is one line naming the file, the line and what is wrong: a missing or unknown
column, a row with more or fewer cells than the header, an empty or non-numeric cell, a
non-finite value, a time that goes backwards, a gap longer than ``max_gap_s`` or a field over
the size limit.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Final

from vib_smoother_ros.cli.common import CliError
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    from collections.abc import Iterator

LENGTH: Final = 'cable_length'
FIELD_LIMIT: Final = 4096  # characters in one cell


@dataclass(frozen=True, slots=True)
class LogInfo:
    """What :func:`scan` found: the command columns, the cable-length column, the span."""

    columns: tuple[str, ...]
    has_length: bool
    rows: int
    t_first: float
    t_last: float


def _header(path: Path, reader: Iterator[list[str]]) -> list[str]:
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise CliError(f'{path}: empty file (expected a header t,linear.x,...)') from None
    if 't' not in header:
        raise CliError(f'{path}:1: no "t" column (header: {",".join(header) or "empty"})')
    unknown = [c for c in header if c not in (*AXES, 't', LENGTH)]
    if unknown or len(set(header)) != len(header) or not any(c in AXES for c in header):
        raise CliError(f'{path}:1: columns must be t, any of {" ".join(AXES)} and optionally '
                       f'{LENGTH}, each once; got {",".join(header)}')
    return header


def rows(path: str | Path, *, max_gap_s: float = math.inf
         ) -> Iterator[tuple[int, dict[str, float]]]:
    """(line number, {column: value}) of every row, checked (module docstring).

    Raises
    ------
    CliError
        One line naming the file, the line and the problem.
    """
    path = Path(path)
    csv.field_size_limit(FIELD_LIMIT)
    try:
        fh = path.open(newline='', encoding='utf-8-sig')  # a spreadsheet's byte-order mark
    except FileNotFoundError:
        raise CliError(f'{path}: no such file') from None
    except OSError as err:
        raise CliError(f'{path}: {err.strerror}') from None
    with fh:
        reader = csv.reader(fh)
        line = 1
        try:
            header = _header(path, reader)
            last = -math.inf
            for cells in reader:
                line = reader.line_num
                if not cells or all(not c.strip() for c in cells):
                    continue
                if len(cells) != len(header):
                    raise CliError(f'{path}:{line}: {len(cells)} cells, the header has '
                                   f'{len(header)}')
                row = {}
                for name, cell in zip(header, cells, strict=True):
                    text = cell.strip()
                    if not text:
                        raise CliError(f'{path}:{line}: empty {name!r} cell')
                    try:
                        if '_' in text:  # float() reads '1_0' as 10: no log means that
                            raise ValueError(text)
                        value = float(text)
                    except ValueError:
                        raise CliError(f'{path}:{line}: {name} = {text[:40]!r} is not a number'
                                       ) from None
                    if not math.isfinite(value):
                        raise CliError(f'{path}:{line}: {name} = {text} is not finite')
                    row[name] = value
                t = row['t']
                if t < last:
                    raise CliError(f'{path}:{line}: t = {t:g} goes back from {last:g}')
                if t - last > max_gap_s and last != -math.inf:
                    raise CliError(f'{path}:{line}: a gap of {t - last:g} s after t = {last:g}; '
                                   'give --max-gap to allow it')
                last = t
                yield line, row
        except csv.Error as err:
            raise CliError(f'{path}:{reader.line_num}: {err}') from None
        except UnicodeDecodeError:
            raise CliError(f'{path}:{line + 1}: not text (UTF-8)') from None


def scan(path: str | Path, *, max_gap_s: float = math.inf) -> LogInfo:
    """Check the whole log (every row) and say what it holds; raises CliError like
    :func:`rows`, and for a log without data rows."""
    path = Path(path)
    first = last = math.nan
    n = 0
    cols: tuple[str, ...] = ()
    has_length = False
    for _, row in rows(path, max_gap_s=max_gap_s):
        if n == 0:
            first = row['t']
            cols = tuple(c for c in row if c in AXES)
            has_length = LENGTH in row
        last = row['t']
        n += 1
    if n == 0:
        raise CliError(f'{path}: no data rows')
    return LogInfo(cols, has_length, n, first, last)
