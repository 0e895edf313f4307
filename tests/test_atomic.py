"""Files written whole: a set written together is all new or all old (runfiles.atomic.write_together)."""

from pathlib import Path

import pytest

from runfiles.atomic import write_together


def _text(content):
    return lambda tmp: Path(tmp).write_text(content, encoding="utf-8")


def test_a_set_written_together_is_all_new(tmp_path):
    a, b = tmp_path / "a.md", tmp_path / "sub" / "b.png"
    a.write_text("old a")
    write_together({a: _text("new a"), b: _text("new b")})
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == ["a.md", "b.png"]


def test_a_failing_writer_leaves_every_old_file_and_no_temporary_one(tmp_path):
    a, b, c = (tmp_path / n for n in ("a.md", "b.md", "c.md"))
    a.write_text("old a")
    b.write_text("old b")

    def fails(tmp):
        Path(tmp).write_text("half")
        raise OSError("No space left on device")

    with pytest.raises(OSError, match="No space"):
        write_together({a: _text("new a"), b: _text("new b"), c: fails})
    assert (a.read_text(), b.read_text(), c.exists()) == ("old a", "old b", False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.md", "b.md"]
