import numpy as np
import pytest

from runfiles.parsers import (DumpFormatError, EventsFormatError, ExitsFormatError, ParseError,
                              ReinjectionFormatError, iter_dump_frames, read_events, read_exit_files,
                              read_exits, read_params, read_reinjections)

from conftest import TINY_RUN


def test_events_of_a_real_run():
    ev = read_events(TINY_RUN / "events.txt")
    assert list(ev.kind[:2]) == ["relaxed", "open"]
    assert ev.kind.iloc[-1] == "end" and ev.reason.iloc[-1] == "done"
    jams = ev[ev.kind == "jam"]
    assert list(jams["index"]) == [1, 2, 3, 4, 5]
    assert (np.diff(ev.exits) >= 0).all() and (np.diff(ev.time) >= 0).all()


def test_exits_of_a_real_run_agree_with_the_exact_counts():
    ex = read_exits(TINY_RUN / "exits.txt")
    ev = read_events(TINY_RUN / "events.txt")
    rj = read_reinjections(TINY_RUN / "reinjected.txt")
    final = int(ev.exits.iloc[-1])
    assert len(rj) == final  # every exit was re-injected exactly once
    assert final <= len(ex) <= final + 10  # crossings include the few disks still falling
    p = read_params(TINY_RUN)
    assert (ex.diameter >= p["d_min"] - 1e-3).all() and (ex.diameter <= p["d_max"] + 1e-3).all()
    assert ex.id.between(1, p["n"]).all()


def test_dump_frames_of_a_real_run():
    frames = list(iter_dump_frames(TINY_RUN / "jams.dump"))
    p = read_params(TINY_RUN)
    assert len(frames) == 5
    for f in frames:
        assert f.natoms == p["n"]
        assert sorted(f["id"]) == list(range(1, p["n"] + 1))
        assert set(f.columns) == {"id", "type", "radius", "x", "y", "vx", "vy", "omegaz"}
    assert frames[0].timestep < frames[1].timestep


def _write(path, text):
    path.write_text(text)
    return path


def test_truncated_last_line_is_an_error(tmp_path):
    text = (TINY_RUN / "events.txt").read_text()
    path = _write(tmp_path / "events.txt", text[:-7])
    with pytest.raises(EventsFormatError, match=r"events.txt, line \d+: last line has no newline: the file is truncated"):
        read_events(path)


def test_empty_files_are_errors(tmp_path):
    for reader, err in ((read_events, EventsFormatError), (read_exits, ExitsFormatError),
                        (read_reinjections, ReinjectionFormatError), (lambda p: list(iter_dump_frames(p)), DumpFormatError)):
        path = _write(tmp_path / "empty.txt", "")
        with pytest.raises(err, match="empty.txt"):
            reader(path)


def test_missing_file(tmp_path):
    with pytest.raises(EventsFormatError, match="does not exist"):
        read_events(tmp_path / "nope.txt")


def test_foreign_file_is_refused(tmp_path):
    path = _write(tmp_path / "events.txt", "Step Temp E_pair\n0 1.0 -3.2\n")
    with pytest.raises(EventsFormatError, match="line 1: no '# silo-jamming events' header"):
        read_events(path)
    with pytest.raises(ExitsFormatError, match="line 1: no massflow/mesh header"):
        read_exits(path)
    with pytest.raises(DumpFormatError, match="line 1: expected 'ITEM: TIMESTEP'"):
        list(iter_dump_frames(path))


def test_binary_garbage_is_refused(tmp_path):
    path = tmp_path / "exits.txt"
    path.write_bytes(b"# ID time\n\x00\x01\x02\n")
    with pytest.raises(ExitsFormatError, match="binary data"):
        read_exits(path)


def _with_field(lines, row, field, value):
    """A copy of the lines with one whitespace-separated field of one row replaced."""
    bad = lines[:]
    tok = bad[row].split()
    tok[field] = value
    bad[row] = " ".join(tok) + "\n"
    return "".join(bad)


def test_corrupt_event_fields(tmp_path):
    lines = (TINY_RUN / "events.txt").read_text().splitlines(keepends=True)
    with pytest.raises(EventsFormatError, match="line 4: unknown event kind 'jma'"):
        read_events(_write(tmp_path / "e1.txt", _with_field(lines, 3, 0, "jma")))
    bad = lines[:]
    bad[3] = " ".join(bad[3].split()[:4]) + "\n"
    with pytest.raises(EventsFormatError, match="line 4: event 'jam' has 4 fields, expected 5"):
        read_events(_write(tmp_path / "e2.txt", "".join(bad)))
    with pytest.raises(EventsFormatError, match="line 7: exit count decreases"):
        read_events(_write(tmp_path / "e3.txt", _with_field(lines, 6, 3, "0")))
    with pytest.raises(EventsFormatError, match="line 5: time 'nan' is not finite"):
        read_events(_write(tmp_path / "e4.txt", _with_field(lines, 4, 2, "nan")))


def test_exits_with_a_missing_column(tmp_path):
    lines = (TINY_RUN / "exits.txt").read_text().splitlines(keepends=True)
    lines[3] = " ".join(lines[3].split()[:-1]) + "\n"
    with pytest.raises(ExitsFormatError, match="line 4: 8 fields, expected 9"):
        read_exits(_write(tmp_path / "exits.txt", "".join(lines)))


def test_exits_low_precision_times_are_parsed_as_printed(tmp_path):
    text = "# ID time  diameter x y z u v w  (ex ey ez, color)\n7  1.235e+04  0.5 0 -0.5 0 0 -40 0\n8  1.235e+04  0.48 0.1 -0.5 0 0 -41 0\n"
    ex = read_exits(_write(tmp_path / "exits.txt", text))
    assert list(ex.id) == [7, 8] and list(ex.time) == [12350.0, 12350.0]


def test_per_process_exit_files_are_merged(tmp_path):
    head = "# ID time  diameter x y z u v w  (ex ey ez, color)\n"
    _write(tmp_path / "exits.txt.0", head + "1  0.52  0.5 0 -0.5 0 0 -40 0\n")
    _write(tmp_path / "exits.txt.1", head + "2  0.51  0.5 0 -0.5 0 0 -40 0\n3  0.53  0.5 0 -0.5 0 0 -40 0\n")
    ex = read_exit_files(tmp_path)
    assert list(ex.id) == [2, 1, 3]


def test_reinjection_gap_is_detected(tmp_path):
    lines = (TINY_RUN / "reinjected.txt").read_text().splitlines(keepends=True)
    del lines[5]
    with pytest.raises(ReinjectionFormatError, match="line 6: exit count 6, expected 5"):
        read_reinjections(_write(tmp_path / "r.txt", "".join(lines)))


def test_truncated_dump_frame(tmp_path):
    lines = (TINY_RUN / "jams.dump").read_text().splitlines(keepends=True)
    path = _write(tmp_path / "jams.dump", "".join(lines[:-20]))
    frames = iter_dump_frames(path)
    for _ in range(4):
        next(frames)
    with pytest.raises(DumpFormatError, match=r"frame at timestep \d+ has 130 of 150 atoms: truncated"):
        next(frames)


def test_dump_with_wrong_atom_count_and_bad_values(tmp_path):
    lines = (TINY_RUN / "jams.dump").read_text().splitlines(keepends=True)
    bad = lines[:]
    bad[3] = "151\n"
    with pytest.raises(DumpFormatError, match="line 160: frame at timestep 27132 declares 151 atoms but has 150"):
        list(iter_dump_frames(_write(tmp_path / "a.dump", "".join(bad))))
    bad = lines[:]
    bad[9] = bad[9].replace(bad[9].split()[3], "x1y", 1)
    with pytest.raises(DumpFormatError, match="line 10: non-numeric value"):
        list(iter_dump_frames(_write(tmp_path / "b.dump", "".join(bad))))
    bad = lines[:]
    bad[9] = " ".join(bad[9].split()[:-1]) + "\n"
    with pytest.raises(DumpFormatError, match="line 10: 7 values, expected 8"):
        list(iter_dump_frames(_write(tmp_path / "c.dump", "".join(bad))))


def test_params_errors(tmp_path):
    with pytest.raises(ParseError, match="params.json: file does not exist"):
        read_params(tmp_path)
    _write(tmp_path / "params.json", "{\"R\": 3.6,\n")
    with pytest.raises(ParseError, match="params.json, line 2: invalid JSON"):
        read_params(tmp_path)
