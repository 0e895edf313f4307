"""The ledger's arch columns: each avalanche row carries the blocking arch of the jam that ended it
(postproc.frames.arches on that jam's dumped frame) and whether the next tap broke it.

The real tiny chain (tests/data/tiny_chain: two segments, jams 1-3 in seg000, 4-5 in seg001) is given
the jam dumps of tests/data/tiny_run, whose jams are the chain's to the last digit: frames 0-2 to
seg000, 3-4 to seg001, as the deck would have written them.
"""

import json
import math
import shutil

import numpy as np
import pandas as pd

from postproc.frames import arches as A
from postproc.storage import ledger as L
from runfiles.avalanches import run_table

from conftest import DATA

META = {"dataset": "tiny", "preset": "tiny", "physics_hash": "a" * 64, "liggghts_version": "LIGGGHTS (Version test)",
        "commit": "0" * 40, "cpu_model": "test cpu", "cores": 2, "run_avalanches": 4, "segment_avalanches": 2}
DUMP = DATA / "tiny_run" / "jams.dump"
SEG_FRAMES = {"seg000": (0, 1, 2), "seg001": (3, 4)}  # jam j is frame j - 1 of tiny_run's dump


def frame_texts(path=DUMP) -> list[str]:
    lines = path.read_text().splitlines(keepends=True)
    starts = [i for i, line in enumerate(lines) if line.startswith("ITEM: TIMESTEP")] + [len(lines)]
    return ["".join(lines[a:b]) for a, b in zip(starts, starts[1:])]


def make_chain(root, seed=1, frames=SEG_FRAMES):
    """The tiny chain under root/runs/R2.80/seed<seed>, each segment with its timing file and its jams.dump."""
    dst = root / "runs" / "R2.80" / f"seed{seed}"
    shutil.copytree(DATA / "tiny_chain", dst)
    texts = frame_texts()
    for k, seg in enumerate(sorted(dst.glob("seg*"))):
        (seg / L.TIMING).write_text(json.dumps({"wall_s": 10.0 + k, "cpu_s": 9.0 + k, "ranks": 1}))
        if seed != 1:
            p = json.loads((seg / "params.json").read_text())
            (seg / "params.json").write_text(json.dumps(dict(p, seed=seed), indent=2))
        if frames.get(seg.name) is not None:
            (seg / "jams.dump").write_text("".join(texts[i] for i in frames[seg.name]))
    return dst


def new_ledger(root):
    led = root / "data" / "tiny"
    L.open_dataset(led, {k: META[k] for k in ("dataset", "preset", "physics_hash", "liggghts_version")})
    return led


def harvested(led, seed=1):
    csv, rec = L.run_paths(led, "2.80", seed)
    return pd.read_csv(csv), json.loads(rec.read_text())


def direct_arches(chain) -> dict[int, dict]:
    """timestep -> postproc.frames.arches' own answer, over every segment's dump."""
    out = {}
    for seg in sorted(chain.glob("seg*")):
        if (seg / "jams.dump").is_file():
            params = A.load_params(seg)
            out.update((r["timestep"], r) for r in A.dump_arches(seg / "jams.dump", params))
    return out


def assert_row_is_arch(row, arch):
    assert row["arch_n"] == arch["n_disks"]
    if arch["n_disks"] == 0:
        assert all(pd.isna(row[c]) for c in ("arch_max_angle", "arch_convex", "arch_span", "arch_height"))
        return
    assert row["arch_span"] == arch["span"] and row["arch_height"] == arch["height"]
    assert bool(row["arch_convex"]) == arch["convex"]
    assert (pd.isna(row["arch_max_angle"]) if arch["max_angle"] is None else row["arch_max_angle"] == arch["max_angle"])


def test_each_avalanche_has_the_arch_of_the_jam_that_ended_it(tmp_path):
    chain = make_chain(tmp_path)
    led = new_ledger(tmp_path)
    rec = L.harvest(led, chain, META)
    table, on_disk = harvested(led)
    assert rec == on_disk
    assert list(table.columns) == L.TABLE_COLUMNS
    pd.testing.assert_frame_equal(table[L.COLUMNS], run_table(None, sorted(chain.glob("seg*"))), check_dtype=False)
    dt = json.loads((chain / "seg000" / "params.json").read_text())["dt"]
    direct = direct_arches(chain)
    assert len(direct) == 5  # jam 1 (the first discharge's end) is dumped too, and is no row's
    for _, row in table.iterrows():
        # the frame dumped at the step of the jam that ended this avalanche: its end time, step * dt
        step = next(s for s in direct if math.isclose(s * dt, row["end"], rel_tol=1e-12))
        assert_row_is_arch(row, direct[step])
    # the tiny run's arches differ from jam to jam: a frame off by one would not match
    assert table["arch_n"].tolist() == [7, 4, 4, 4]
    assert table["arch_span"].nunique() == 4
    assert rec["arches"] == {"with_frame": 4, "with_arch": 4, "jam_dump_every": 1, "not_dumped": 0,
                             "frame_missing": 0, "problems": []}
    assert rec["orifice_packing"]["jams"] == 5
    assert L.check([led]) == []


def test_tap_broke_says_the_next_avalanche_is_not_null(tmp_path):
    chain = make_chain(tmp_path)
    # avalanche 3 (jam 3 -> jam 4) made null: no disk leaves between them; the frames are unchanged
    ev = chain / "seg001" / "events.txt"
    ev.write_text(ev.read_text().replace(" 173 ", " 171 ").replace(" 182 ", " 171 "))
    led = new_ledger(tmp_path)
    L.harvest(led, chain, META)
    table, rec = harvested(led)
    assert table["null"].tolist() == [False, False, True, False]
    assert table["tap_broke"].iloc[:-1].tolist() == (~table["null"].shift(-1).iloc[:-1].astype(bool)).tolist()
    assert table["tap_broke"].iloc[:-1].tolist() == [True, False, True]
    assert pd.isna(table["tap_broke"].iloc[-1])  # the last tap is not in the table
    assert rec["null_avalanches"] == 1 and L.check([led]) == []


def old_form(led, chain, seed=1):
    """Rewrite a harvested run as the ledger wrote it before the arches: the avalanche columns only,
    no `arches` in the record."""
    csv, rec_path = L.run_paths(led, "2.80", seed)
    text = run_table(None, L.finished_segments(chain)).to_csv(index=False)
    csv.write_text(text)
    rec = json.loads(rec_path.read_text())
    rec.pop("arches")
    rec["table_sha256"] = L._text_sha256(text)
    rec_path.write_text(json.dumps(rec, indent=2, sort_keys=True) + "\n")
    return csv, rec_path


def test_old_and_new_tables_check_and_load_together_and_both_still_catch_tampering(tmp_path):
    led = new_ledger(tmp_path)
    new_chain, old_chain = make_chain(tmp_path, 1), make_chain(tmp_path, 2)
    L.harvest(led, new_chain, META)
    L.harvest(led, old_chain, META)
    old_csv, old_rec = old_form(led, old_chain, 2)
    assert old_csv.read_text().splitlines()[0] == ",".join(L.COLUMNS)
    assert L.check([led]) == []
    table, records = L.load([led])
    assert list(table.columns) == L.COLUMNS and len(table) == 8 and len(records) == 2
    assert sorted(table["seed"].unique()) == [1, 2]
    assert L.harvest(led, old_chain, META)["segments"] == 2  # already there: its table stays as it is
    assert "arch_n" not in old_csv.read_text()

    # an edited old table is still refused (the null count, the checksum) ...
    keep = old_csv.read_text()
    old_csv.write_text(keep.replace("2.8,2,2,19,", "2.8,2,2,0,").replace(",0,2.40102803622501,2.91009480369555,False",
                                                                          ",0,2.40102803622501,2.91009480369555,True"))
    problems = L.check([led])
    assert any("null avalanches" in p and str(old_csv) in p for p in problems)
    assert any("checksum" in p and str(old_csv) in p for p in problems)
    old_csv.write_text(keep)
    # ... and so is a new one whose arch columns were edited, by name and line
    new_csv, new_rec = L.run_paths(led, "2.80", 1)
    lines = new_csv.read_text().splitlines(keepends=True)
    cells = lines[2].rstrip("\n").split(",")
    k = lines[0].rstrip("\n").split(",").index("tap_broke")
    assert cells[k] == "True"
    cells[k] = "False"  # row 2's tap_broke
    lines[2] = ",".join(cells) + "\n"
    new_csv.write_text("".join(lines))
    problems = L.check([led])
    assert any("checksum" in p and str(new_csv) in p for p in problems)
    assert any(f"{new_csv}, line 3: tap_broke = 'False'" in p for p in problems)
    # a table and a record of different forms do not pass for one another
    shutil.copy(old_csv, new_csv)
    assert any("lacks the arch columns but its record" in p for p in L.check([led]))


def test_a_missing_or_truncated_dump_costs_only_its_segments_arch_columns(tmp_path):
    led = new_ledger(tmp_path)
    chain = make_chain(tmp_path, frames={"seg000": (0, 1, 2)})  # seg001 lost its dump
    rec = L.harvest(led, chain, META)
    table, _ = harvested(led)
    pd.testing.assert_frame_equal(table[L.COLUMNS], run_table(None, sorted(chain.glob("seg*"))), check_dtype=False)
    # avalanches 1, 2 end at jams 2, 3 (seg000); 3, 4 at jams 4, 5 (seg001)
    assert table["arch_n"].iloc[:2].tolist() == [7, 4] and table["arch_n"].iloc[2:].isna().all()
    assert table[["arch_max_angle", "arch_convex", "arch_span"]].iloc[2:].isna().all().all()
    assert table["tap_broke"].iloc[:3].tolist() == [True, True, True]  # from the events: no dump needed
    assert rec["arches"]["with_frame"] == 2 and rec["arches"]["frame_missing"] == 2
    assert rec["arches"]["problems"] == [f"{chain / 'seg001' / 'jams.dump'}: missing"]
    assert rec["orifice_packing"]["jams"] == 3
    assert L.check([led]) == []

    # a dump that lacks one jam's frame: that row only
    (chain / "seg000" / "jams.dump").write_text("".join(frame_texts()[i] for i in (0, 1)))
    shutil.rmtree(led)
    led = new_ledger(tmp_path)
    rec = L.harvest(led, chain, META)
    table, _ = harvested(led)
    assert table["arch_n"].iloc[0] == 7 and table["arch_n"].iloc[1:].isna().all()
    lacks = f"{chain / 'seg000' / 'jams.dump'}: no frame at step 73909 of jam 3 (the end of avalanche 2)"
    assert sorted(rec["arches"]["problems"]) == [lacks, f"{chain / 'seg001' / 'jams.dump'}: missing"]
    (chain / "seg000" / "jams.dump").write_text("".join(frame_texts()[i] for i in (0, 1, 2)))

    # a dump cut in the middle of a frame, and one cut in the middle of a line
    text = "".join(frame_texts()[i] for i in (3, 4))
    for cut in (text[:text.rindex("\n", 0, len(text) - 2000) + 1], text[:-7]):
        (chain / "seg001" / "jams.dump").write_text(cut)
        shutil.rmtree(led)
        led = new_ledger(tmp_path)
        rec = L.harvest(led, chain, META)
        table, _ = harvested(led)
        assert len(table) == 4 and table["arch_n"].iloc[2:].isna().all() and table["arch_n"].iloc[0] == 7
        (why,) = rec["arches"]["problems"]
        assert str(chain / "seg001" / "jams.dump") in why and "truncated" in why and "not used" in why
        assert rec["orifice_packing"]["jams"] == 3  # the readable dump only
        assert L.check([led]) == []


def test_frames_are_matched_by_their_step_not_their_count(tmp_path):
    """Only every 2nd jam dumped (output.jam_dump_every = 2: jams 2 and 4), and a stray frame at a step
    that is no jam's: each avalanche still gets the frame of its own jam, or none."""
    led = new_ledger(tmp_path)
    chain = make_chain(tmp_path, frames={"seg000": (1,), "seg001": (3,)})
    for seg in chain.glob("seg*"):
        p = json.loads((seg / "params.json").read_text())
        (seg / "params.json").write_text(json.dumps(dict(p, jam_dump_every=2), indent=2))
    stray = frame_texts()[0].replace("ITEM: TIMESTEP\n27132\n", "ITEM: TIMESTEP\n80000\n")
    dump = chain / "seg001" / "jams.dump"
    dump.write_text(stray + dump.read_text())
    rec = L.harvest(led, chain, META)
    table, _ = harvested(led)
    direct = direct_arches(chain)
    assert_row_is_arch(table.iloc[0], direct[60980])  # avalanche 1 ends at jam 2
    assert_row_is_arch(table.iloc[2], direct[82221])  # avalanche 3 ends at jam 4
    assert table["arch_n"].iloc[[1, 3]].isna().all()  # jams 3 and 5 were not dumped
    note = rec["arches"]
    assert (note["with_frame"], note["not_dumped"], note["frame_missing"]) == (2, 2, 0)
    assert len(note["problems"]) == 1 and "step 80000" in note["problems"][0]
    assert L.check([led]) == []


def test_a_frame_without_an_arch_gives_arch_n_0_and_no_measures(tmp_path):
    """Jam 3's frame with the disks on the right bottom panel lifted off it: postproc.frames.arches finds no arch."""
    texts = frame_texts()
    params = A.load_params(DATA / "tiny_run")
    right = A.Silo.from_params(params).panels()[1]
    lines = texts[2].splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    assert lines[k].split()[2:] == ["id", "type", "radius", "x", "y", "vx", "vy", "omegaz"]
    head, atoms = "\n".join(lines[:k + 1]) + "\n", "\n".join(lines[k + 1:])
    lifted = []
    for line in atoms.splitlines():
        tok = line.split()
        r, x, y = map(float, tok[2:5])
        if A.panel_contact(np.array([[x, y]]), np.array([r]), right, 0.01)[0][0]:
            tok[4] = f"{y + 0.05:g}"
        lifted.append(" ".join(tok))
    assert lifted != atoms.splitlines()
    frame = head + "\n".join(lifted) + "\n"
    (tmp_path / "one.dump").write_text(frame)
    (direct,) = A.dump_arches(tmp_path / "one.dump", params)
    assert direct["n_disks"] == 0 and "right bottom" in direct["reason"]

    led = new_ledger(tmp_path)
    chain = make_chain(tmp_path)
    (chain / "seg000" / "jams.dump").write_text(texts[0] + texts[1] + frame)
    rec = L.harvest(led, chain, META)
    table, _ = harvested(led)
    assert_row_is_arch(table.iloc[1], direct)  # avalanche 2 ends at jam 3
    assert table["arch_n"].tolist() == [7, 0, 4, 4]
    assert rec["arches"]["with_frame"] == 4 and rec["arches"]["with_arch"] == 3
    assert L.check([led]) == []


def test_an_old_record_still_gets_its_packing_and_keeps_its_table(tmp_path):
    led = new_ledger(tmp_path)
    chain = make_chain(tmp_path, frames={})
    L.harvest(led, chain, META)
    csv, rec_path = old_form(led, chain)
    table_before, rec_before = csv.read_bytes(), json.loads(rec_path.read_text())
    make_chain(tmp_path / "again")
    added, skipped = L.add_packing(led, [tmp_path / "again" / "runs"])
    assert (added, skipped) == (1, [])
    rec = json.loads(rec_path.read_text())
    assert rec.pop("orifice_packing")["jams"] == 5 and rec == rec_before
    assert csv.read_bytes() == table_before and L.check([led]) == []


def test_tables_harvested_before_arch_height_check_and_load_with_it_empty(tmp_path):
    led = new_ledger(tmp_path)
    L.harvest(led, make_chain(tmp_path, 1), META)
    L.harvest(led, make_chain(tmp_path, 2), META)
    csv, rec_path = L.run_paths(led, "2.80", 2)
    full = pd.read_csv(csv)
    assert full["arch_height"].notna().any()
    text = full.drop(columns="arch_height").to_csv(index=False)  # the table as harvested before arch_height
    csv.write_text(text)
    rec = json.loads(rec_path.read_text())
    rec["table_sha256"] = L._text_sha256(text)
    rec_path.write_text(json.dumps(rec, indent=2, sort_keys=True) + "\n")
    assert L.check([led]) == []
    table, older = L.load_arches([led])
    assert older == 0 and list(table.columns) == L.TABLE_COLUMNS
    assert table.loc[table.seed == 2, "arch_height"].isna().all() and table.loc[table.seed == 1, "arch_height"].notna().any()
    # in the new form a height is required with an arch
    L.harvest(led, make_chain(tmp_path, 3), META)
    csv3, _ = L.run_paths(led, "2.80", 3)
    t3 = pd.read_csv(csv3)
    row = int(np.flatnonzero(t3["arch_n"].fillna(0).to_numpy() > 0)[0])
    t3.loc[row, "arch_height"] = np.nan
    csv3.write_text(t3.to_csv(index=False))
    assert any(f"{csv3}, line {row + 2}: an arch of" in p and "height" in p for p in L.check([led]))
