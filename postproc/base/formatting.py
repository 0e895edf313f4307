"""Numbers as the reports and summaries print them, tables and lists as the pages print them, and a
command's result as it prints it."""

from __future__ import annotations

import json
import math


def fmt(value, digits: int = 4, err=None) -> str:
    """A number for reports and summaries: 'n/a' when missing or not finite, `value ± err` when an error is given."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}g}"
    if err is not None and isinstance(err, (int, float)) and math.isfinite(err):
        text += f" ± {err:.2g}"
    return text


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
