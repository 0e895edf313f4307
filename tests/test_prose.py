"""The generated prose is readable: no sentence over 40 words and no table over 7 columns, on every page
the docs rule generates and in the README's block.  The measure itself is checked on text of known breaches."""

from pathlib import Path

import pytest

from postproc import pages
from postproc.pages import assemble
from prose import MAX_COLUMNS, MAX_WORDS, breaches

REPO = Path(__file__).resolve().parent.parent
GENERATED = pages.files()


def _block(readme: str) -> str:
    return readme.split(assemble.BEGIN, 1)[1].split(assemble.END, 1)[0]


def test_the_readmes_results_block_is_short_and_readable():
    block = _block((REPO / "README.md").read_text(encoding="utf-8"))
    assert breaches(block, "README.md (results block)") == []
    assert len(block.strip().splitlines()) <= 30
    widths = [len(line.strip().strip("|").split("|")) for line in block.splitlines() if line.startswith("|")]
    assert widths and max(widths) <= 4


@pytest.mark.parametrize("name", GENERATED)
def test_every_generated_page_is_readable(name):
    found = breaches((REPO / "docs" / name).read_text(encoding="utf-8"), f"docs/{name}")
    assert not found, f"{len(found)} breaches, the first: {found[0]}"


@pytest.mark.parametrize("name", GENERATED)
def test_every_generated_page_is_short(name):
    n = len((REPO / "docs" / name).read_text(encoding="utf-8").splitlines())
    limit = pages.MAX_INDEX_LINES if name == pages.INDEX else pages.MAX_PAGE_LINES
    assert n <= limit, f"docs/{name} has {n} lines, more than {limit}"


def test_the_index_answers_first():
    page = (REPO / "docs" / pages.INDEX).read_text(encoding="utf-8")
    assert page.split("\n## ", 1)[1].startswith("The answer")


def test_the_readme_is_at_most_200_lines():
    assert len((REPO / "README.md").read_text(encoding="utf-8").splitlines()) <= 200


def test_the_measure_finds_a_long_sentence_and_a_wide_table_and_passes_short_ones():
    long = " ".join(["word"] * (MAX_WORDS + 1)) + "."
    text = "# A heading of many words " + "x " * 50 + "\n\nA short one. " + long + "\n\n" + \
        "|" + "a|" * (MAX_COLUMNS + 1) + "\n|" + "---|" * (MAX_COLUMNS + 1) + "\n| a | b |\n"
    found = breaches(text, "t.md")
    assert len(found) == 2
    assert found[0].startswith("t.md:3: a sentence of 41 words")
    assert found[1] == f"t.md:5: a table of {MAX_COLUMNS + 1} columns"
    assert breaches("Two sentences. Each short, with a [link of words](x.md) and ![an image](y.png).", "t") == []


def test_the_verdict_page_is_readable():
    page = (REPO / "docs" / "beyond.md").read_text(encoding="utf-8")
    assert breaches(page, "docs/beyond.md") == []


def test_the_measure_finds_each_kind_of_cell_that_holds_more_than_one_value():
    row = ("| a | 1.0 ± 0.1, 2.0 ± 0.2 | x (+1.0σ); y (-2.0σ) | 2, 4, 5 | 0.000 ± 0.000 | 5900 in 36 runs "
           "| 0 of 400 (< 0.0075) |")
    found = breaches(f"| h | h | h | h | h | h | h |\n|---|---|---|---|---|---|---|\n{row}\n", "t.md")
    assert [f.split(": ")[1] for f in found] == ["two values with errors", "two deviations", "a list of values",
                                                 "a zero error (give a bound)", "two counts", "a count beside a value"]
    assert all(f.startswith("t.md:3:") for f in found)
    one = "| a | 0.155 ± 0.018<br>(-2.05σ) | < 0.005 | 3 of 31 | 5155 (4527–5940) | 1.040 ± 0.004 | (0°, 180°] |"
    assert breaches(f"| h | h | h | h | h | h | h |\n|---|---|---|---|---|---|---|\n{one}\n", "t.md") == []
