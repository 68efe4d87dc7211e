"""The figures the README's prose copies from the studies' tables, rewritten from the tables.

A :class:`Quote` is the README's own words with a ``{}`` where each figure goes, and its
figures are cells of ``studies/STUDY/table.csv`` (:class:`Figure`); :func:`quoted` puts each
figure in its place, in the README's text, so that ``python -m coop.analysis.readme_tables``
rewrites the prose as it rewrites the tables, and its ``--check`` (a test) fails when a quoted
figure differs from its table. Words that are edited in the README must be edited here too:
a quote that is not in the README exactly once is an error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from coop.analysis.tables import study_row
from coop.errors import ConfigError


@dataclass(frozen=True)
class Figure:
    """A cell of a study's table: ``column`` of the row of ``study`` whose first cells are
    ``row``, written with ``fmt`` (a format of its number; None: the cell as the table has it)."""

    study: str
    row: tuple[str, ...]
    column: str
    fmt: str | None = None

    def text(self, studies_dir: Path) -> str:
        cell = study_row(self.study, studies_dir, self.row)[self.column]
        return cell if self.fmt is None else self.fmt.format(float(cell))


@dataclass(frozen=True)
class Quote:
    """Words of the README's prose that copy figures from the studies' tables: ``text`` with a
    ``{}`` where each of ``figures`` goes (a line break may stand for any space of ``text``)."""

    text: str
    figures: tuple[Figure, ...]

    def pattern(self) -> re.Pattern:
        """The quote with any number (or "-") at each ``{}`` and any run of spaces at each space."""
        parts = [r"\s+".join(map(re.escape, re.split(r"\s+", part))) for part in self.text.split("{}")]
        return re.compile(r"(-|-?\d+(?:\.\d+)?)".join(parts))


#: The README's prose figures copied from a study (each quote must occur once in the README).
README_QUOTES = (
    Quote(
        "the object's slip in the grasp over the circles, {} mm in the observer run",
        (Figure("delay", ("1", "0"), "slip [mm]"),),
    ),
    Quote(
        "the backward difference's velocity error grows to {} rad/s (the observer's: {}) and its "
        "force error to {} N (the observer's: {} N, the oracle's: {} N)",
        (
            Figure("velocity", ("difference", "200 counts/deg"), "a255 vel. est. RMS err [rad/s]"),
            Figure("velocity", ("observer", "200 counts/deg"), "a255 vel. est. RMS err [rad/s]"),
            Figure("velocity", ("difference", "200 counts/deg"), "a255 force RMS err [N]"),
            Figure("velocity", ("observer", "200 counts/deg"), "a255 force RMS err [N]"),
            Figure("velocity", ("oracle", "200 counts/deg"), "a255 force RMS err [N]"),
        ),
    ),
    Quote(
        "the CRS pair's observer row is {} N and {} / {} mm",
        (
            Figure("velocity", ("observer", "ideal"), "a465 force RMS err [N]"),
            Figure("velocity", ("observer", "ideal"), "a465 track RMS [mm]"),
            Figure("velocity", ("observer", "ideal"), "a255 track RMS [mm]"),
        ),
    ),
    Quote(
        "it leaks into the normal force ({} N of error at 2 kg)",
        (Figure("mass-heavy", ("2.0", "zero"), "a465 force RMS err [N]", "{:.0f}"),),
    ),
    Quote("{} N with beta 5)", (Figure("mass-heavy", ("0.1", "dynamics_share"), "a465 force RMS err [N]"),)),
    Quote(
        "force RMS {} N exact, {} N at -5 %, {} N at -20 %",
        (
            Figure("mismatch", ("1.0", "1.0"), "a465 force RMS err [N]", "{:.2f}"),
            Figure("mismatch", ("0.95", "1.0"), "a465 force RMS err [N]", "{:.1f}"),
            Figure("mismatch", ("0.8", "1.0"), "a465 force RMS err [N]", "{:.1f}"),
        ),
    ),
)


def quoted(text: str, studies_dir: Path, study: str | None = None, quotes=README_QUOTES) -> str:
    """``text`` with the figures of every quote (those of ``study`` only, if given) rewritten
    from ``studies_dir``. A text with none of the quotes (another README) is left as it is; one
    with some must have each exactly once, else ConfigError (its words were edited: edit the
    quote too)."""
    found = [list(q.pattern().finditer(text)) for q in quotes]
    if not any(found):
        return text
    for quote, matches in zip(quotes, found):
        if len(matches) != 1:
            raise ConfigError(
                "README quote", quote.text, f"make it occur once in the README, not {len(matches)} times"
            )
    for quote in quotes:
        if study is not None and any(f.study != study for f in quote.figures):
            continue
        m = next(quote.pattern().finditer(text))
        pieces, last = [], m.start()
        for i, figure in enumerate(quote.figures, start=1):
            pieces += [text[last : m.start(i)], figure.text(studies_dir)]
            last = m.end(i)
        text = text[: m.start()] + "".join(pieces) + text[last:]
    return text
