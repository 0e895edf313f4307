"""Numbers as the reports and summaries print them, and a command's result as it prints it."""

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


def emit(result, as_json: bool, text, figure=None, figure_path=None) -> int:
    """Write the result's figure if asked, print it as JSON or as text(result); exit status 0."""
    if figure_path:
        figure(result, figure_path)
    print(json.dumps(result, indent=2) if as_json else text(result))
    return 0
