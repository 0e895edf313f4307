"""A generated block inside a hand-written page: the text between a begin and an end marker line."""

from __future__ import annotations

from pathlib import Path

from .atomic import write_text_atomic


def replace_block(text: str, begin: str, end: str, block: str, what: str = "the page") -> str:
    """`text` with everything from its `begin` marker to its `end` marker replaced by `block` (which
    carries the markers again); an error, naming `what`, without exactly one of each in that order."""
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        raise ValueError(f"{what} needs one '{begin}' line followed by one '{end}' line")
    head, rest = text.split(begin, 1)
    return head + block + rest.split(end, 1)[1]


def write_block(page, begin: str, end: str, block: str) -> None:
    """Replace the generated block of the file `page` (replace_block), writing it atomically."""
    page = Path(page)
    write_text_atomic(page, replace_block(page.read_text(encoding="utf-8"), begin, end, block, str(page)))
