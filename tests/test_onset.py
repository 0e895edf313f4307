"""runfiles.onset on a two-segment chain of known onsets: exits during a tap, a null, and first exits
at known delays after the tap's end, the second segment's exits counted on from where the first ended."""

import json
import math

import pytest

from runfiles import onset
from runfiles.avalanches import SequenceError

INJ_HEAD = "# silo-jamming re-injections; exits time[s] x y mass[g]\n"


def segment(path, events, exit_times, first_exit=1, unjam="tap"):
    path.mkdir(parents=True)
    (path / "params.json").write_text(json.dumps({"R": 3.4, "seed": 7, "jam_quiet_time": 0.18, "tap_period": 0.125,
                                                  "unjam": unjam}))
    (path / "events.txt").write_text("# silo-jamming events; kind index time[s] exits vmax[cm/s]\n" + events)
    (path / "reinjected.txt").write_text(INJ_HEAD + "".join(f"{k} {t!r} 0.0 30.0 0.15\n"
                                                            for k, t in enumerate(exit_times, first_exit)))


@pytest.fixture
def run(tmp_path):
    segment(tmp_path / "run" / "seg000",
            "relaxed 0 0.5 0 0.1\nopen 0 0.5 0 0.1\njam 1 2.0 10 1.0\n"
            "tap 1 2.0 10 1.0\ntapend 1 2.0625 12 50\njam 2 2.5 20 1.0\n"      # 2 exits during the tap
            "tap 2 2.5 20 1.0\ntapend 2 2.5625 20 40\njam 3 3.0 20 1.0\n"      # a null
            "tap 3 3.0 20 1.0\ntapend 3 3.0625 20 30\njam 4 3.5 25 1.0\n"      # first exit 0.1375 s after the tap
            "end 4 3.5 25 1.0 segment\n",
            [1.0 + 0.1 * k for k in range(10)] + [2.03, 2.05] + [2.1 + 0.04 * k for k in range(8)] + [3.2] + [3.3] * 4)
    segment(tmp_path / "run" / "seg001",
            "resume 1 3.5 25 1.0\ntap 4 3.5 25 1.0\ntapend 4 3.5625 25 20\njam 5 3.8 27 1.0\n"
            "tap 5 3.8 27 1.0\ntapend 5 3.8625 27 20\nend 5 3.9 27 1.0 segment\n",  # tap 5: no jam in the segment
            [3.5625, 3.7], first_exit=26)  # the first at the tap's very end
    return tmp_path / "run"


def test_each_tap_gets_its_exits_during_it_its_null_and_its_first_exits_delay(run):
    t = onset.onsets([run])
    assert list(t["tap"]) == [1, 2, 3, 4] and list(t["segment"]) == ["seg000"] * 3 + ["seg001"]
    assert list(t["null"]) == [False, True, False, False] and list(t["in_tap"]) == [2, 0, 0, 0]
    assert math.isnan(t["delay"][0]) and math.isnan(t["delay"][1])
    assert t["delay"][2] == pytest.approx(0.1375) and t["delay"][3] == 0.0
    s = onset.summary(t, onset.quiet_margin(run))
    assert s.iloc[0]["margin"] == pytest.approx(0.18 - 0.0625)
    assert (s.iloc[0]["taps"], s.iloc[0]["nulls"], s.iloc[0]["exits_in_tap"], s.iloc[0]["after_tap"]) == (4, 1, 1, 2)
    assert s.iloc[0]["later_than_margin"] == 1 and s.iloc[0]["delay_max"] == pytest.approx(0.1375)


def test_an_exit_that_reinjected_txt_does_not_hold_or_holds_before_the_tap_ended_is_an_error(run, capsys):
    (run / "seg001" / "reinjected.txt").write_text(INJ_HEAD + "27 3.7 0.0 30.0 0.15\n")
    with pytest.raises(SequenceError, match="seg001/reinjected.txt: no exit 26"):
        onset.onsets([run])
    assert onset.main([str(run)]) == 1 and "error:" in capsys.readouterr().err
    (run / "seg001" / "reinjected.txt").write_text(INJ_HEAD + "26 3.55 0.0 30.0 0.15\n27 3.7 0.0 30.0 0.15\n")
    with pytest.raises(SequenceError, match="precedes the end of tap 4"):
        onset.onsets([run])


def test_the_margin_is_the_quiet_time_less_the_taps_half_period_or_all_of_it_after_a_kick(run, tmp_path, capsys):
    assert onset.quiet_margin(run) == pytest.approx(0.18 - 0.0625)
    segment(tmp_path / "kick" / "seg000", "relaxed 0 0.5 0 0.1\n", [], unjam="local")
    assert onset.quiet_margin(tmp_path / "kick") == pytest.approx(0.18)
    assert onset.main([str(run), str(tmp_path / "kick")]) == 1 and "different margins" in capsys.readouterr().err
    assert onset.main([str(run)]) == 0 and "later_than_margin" in capsys.readouterr().out
