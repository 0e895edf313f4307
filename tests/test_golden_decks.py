"""Every rendered deck is byte-identical to the committed reference (tests/golden_decks.py rewrites it
when a change of the decks is the point; the physics hash then changes too, starting new data sets)."""

import json

from golden_decks import digests

from conftest import DATA


def test_rendered_decks_are_byte_identical_to_the_reference():
    want = json.loads((DATA / "golden_decks.json").read_text())
    have = digests()
    assert sorted(have) == sorted(want)
    changed = [k for k in want if have[k] != want[k]]
    assert not changed, f"rendered files changed: {changed}"
