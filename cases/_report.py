"""Report plumbing shared by the cases: the run context, a report section, Markdown tables."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

__all__ = ["CaseContext", "Section", "md_table", "fmt", "save_figure"]


@dataclass(frozen=True)
class CaseContext:
    """What a case gets: where to write figures, quick or full settings, the seed, a logger."""

    out: Path
    full: bool = False
    seed: int = 0
    t0: float = field(default_factory=time.perf_counter)

    def log(self, msg: str) -> None:
        """One progress line on stderr, stamped with the seconds since the case started."""
        print(f"  [{time.perf_counter() - self.t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

    def figure_path(self, name: str) -> Path:
        self.out.mkdir(parents=True, exist_ok=True)
        return self.out / name


@dataclass(frozen=True)
class Section:
    """A case's part of the report: a title, Markdown body, and the PNG files it wrote."""

    title: str
    markdown: str
    figures: tuple[str, ...] = ()


def fmt(x, digits: int = 6) -> str:
    """Format a number for a table (``inf`` and ``nan`` spelled out, ints as ints)."""
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return str(x)
    if xf != xf:
        return "nan"
    if xf in (float("inf"), float("-inf")):
        return "∞" if xf > 0 else "−∞"
    return f"{xf:.{digits}g}"


def md_table(header: Sequence[str], rows: Sequence[Sequence], digits: int = 6) -> str:
    """A GitHub-flavoured Markdown table (a ``|`` inside a cell, as in ``|S|``, is escaped)."""
    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(cell(fmt(v, digits)) for v in r) + " |")
    return "\n".join(lines)


def save_figure(fig, path, dpi: int = 110) -> None:
    """Lay out, write and close a matplotlib figure (every case's figures end this way)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
