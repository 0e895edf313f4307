"""What a generated page may hold: sentences under MAX_WORDS words, tables of at most MAX_COLUMNS
columns, and one value with its error per table cell: the rule for every page the docs rule generates.

A cell's first line holds the value; a second line (after `<br>`) may hold its deviation in σ or its
count, and nothing more."""

from __future__ import annotations

import re

MAX_WORDS = 40
MAX_COLUMNS = 7

_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=\S)")
_IMAGE = re.compile(r"!\[[^\]]*\]\([^)]*\)")
_LINK = re.compile(r"\[([^\]]*)\]\([^)]*\)")
_NUMBER = r"[-+−]?\d[\d.]*(?:e[-+]?\d+)?"
_CELL_BREACHES = (  # (pattern, what it finds), over each line of a cell
    (re.compile("±.*±"), "two values with errors"),
    (re.compile("σ.*σ"), "two deviations"),
    (re.compile(rf"^\s*{_NUMBER}(?:\s*[,;]\s*{_NUMBER})+\s*$"), "a list of values"),
    (re.compile(r"±\s*0(?:\.0*)?(?![\d.])"), "a zero error (give a bound)"),
    (re.compile(rf"\b\d+ in \d+ runs\b"), "two counts"),
    (re.compile(rf"\b\d+ of \d+\b.*\d|\d.*\b\d+ of \d+\b"), "a count beside a value"),
)


def breaches(text: str, where: str) -> list[str]:
    """Each sentence of more than MAX_WORDS words and each table of more than MAX_COLUMNS columns, as
    'where:line: what'.  Headings, images and code blocks are not prose; a table row is not a sentence."""
    out, fenced, para, start = [], False, [], 0

    def flush():
        words_text = _LINK.sub(r"\1", _IMAGE.sub("", " ".join(para)))
        for sentence in _SENTENCE_END.split(words_text):
            n = len(sentence.split())
            if n > MAX_WORDS:
                out.append(f"{where}:{start}: a sentence of {n} words: {sentence[:80]}…")

    for i, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if s.startswith("```"):
            fenced = not fenced
            continue
        if fenced or s.startswith("<!--"):
            continue
        if s.startswith("|"):
            cols = len(s.strip("|").split("|"))
            if re.fullmatch(r"\|[\s:|-]+\|", s) is None and cols > MAX_COLUMNS:
                out.append(f"{where}:{i}: a table of {cols} columns")
            out += cell_breaches(s, f"{where}:{i}")
            continue
        if not s or s.startswith("#"):
            if para:
                flush()
            para = []
            continue
        if not para:
            start = i
        para.append(s)
    if para:
        flush()
    return out


def cell_breaches(row: str, where: str) -> list[str]:
    """Each cell of a table row that holds more than one value with its error, as 'where: what: cell'.
    Links and images are not values."""
    out = []
    for cell in row.strip().strip("|").split("|"):
        cell = _LINK.sub(r"\1", _IMAGE.sub("", cell)).strip()
        for line in cell.split("<br>"):
            for pattern, what in _CELL_BREACHES:
                if pattern.search(line):
                    out.append(f"{where}: {what}: {cell[:80]}")
                    break
    return out
