"""Numbers as the reports and summaries print them."""

from __future__ import annotations

import math


def fmt(value, digits: int = 4, err=None) -> str:
    """A number for reports and summaries: 'n/a' when missing or not finite, `value ± err` when an error is given."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}g}"
    if err is not None and isinstance(err, (int, float)) and math.isfinite(err):
        text += f" ± {err:.2g}"
    return text
