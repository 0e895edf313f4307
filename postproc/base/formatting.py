"""Numbers as the reports and summaries print them, tables and lists as the pages print them, and a
command's result as it prints it."""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys


def fmt(value, digits: int = 4, err=None) -> str:
    """A number for reports and summaries: 'n/a' when missing or not finite, `value ± err` when an error is
    given, and `value ± n/a` when the error given is missing or not finite (a fit at its bound)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}g}"
    if err is not None:
        text += f" ± {err:.2g}" if isinstance(err, (int, float)) and math.isfinite(err) else " ± n/a"
    return text


def pm(value, err, digits: int | None = 3) -> str:
    """A value ± its error for a page's cell: to `digits` decimals, or to the error's first significant
    digit where `digits` would round a non-zero error to 0; with digits=None, to the error's second
    significant digit or to the units, whichever is finer.  The value alone without a finite error, and
    '–' without a finite value."""
    if value is None or not math.isfinite(value):
        return "–"
    if digits is None:
        digits = max(0, 1 - math.floor(math.log10(err))) if err is not None and math.isfinite(err) and err > 0 else 0
    if err is None or not math.isfinite(err):
        return f"{value:.{digits}f}"
    if 0 < err and round(err, digits) == 0:
        digits = -math.floor(math.log10(err))
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def sigma(z: float, digits: int = 1) -> str:
    """A signed deviation in σ; one that rounds to zero has no sign ("0.0σ", not "-0.0σ")."""
    return f"{0:.{digits}f}σ" if round(z, digits) == 0 else f"{z:+.{digits}f}σ"


def md(head: list[str], rows: list[list[str]]) -> list[str]:
    """A markdown table, as lines."""
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *("| " + " | ".join(r) + " |" for r in rows)]


def and_list(items: list[str]) -> str:
    """'a', 'a and b', 'a, b and c'."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def emit(result, as_json: bool, text, figure=None, figure_path=None) -> int:
    """Write the result's figure if asked, print it as JSON or as text(result); exit status 0."""
    if figure_path:
        figure(result, figure_path)
    print(json.dumps(result, indent=2) if as_json else text(result))
    return 0


def refuses(*errors):
    """A command's main whose refusals, raised as one of `errors`, print as 'error: …' on stderr and exit 1."""
    def wrap(main):
        @functools.wraps(main)
        def run(argv=None) -> int:
            try:
                return main(argv)
            except errors as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 1
        return run
    return wrap


def ledgers_command(doc: str, figure: str | None = None) -> argparse.ArgumentParser:
    """The parser of a command over data sets of one physics: its module's docstring as the help, the
    data set folders (data/<dataset>), --json for the result as JSON, and --figure where `figure` says
    what the figure shows."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ledgers", nargs="+", help="data set folders (data/<dataset>) of one physics")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    if figure:
        ap.add_argument("--figure", default=None, help=f"write {figure} here")
    return ap
