"""The held jam (decks.heldjam, postproc.frames.held): a jam of the ledger's physics held 30 s without a tap.

The jam docs/engines/heldjam_jam/ is the last jam of a `published` run at R = 4.75 (seed 531881778,
segment 3, jam 41): its arch of 12 disks has an angle of 207°, a defect, so that it is a fragile one.
"""
import json
from pathlib import Path

import numpy as np
from decks.heldjam import HOLD_SECONDS, frame_of, held_params, hold
from postproc.frames.held import verdict
from postproc.pages.speed import section
from settings.config import load_config

REPO = Path(__file__).parent.parent
DATA = REPO / "docs" / "engines" / "heldjam_jam"
PARAMS = json.loads((DATA / "params.json").read_text())


def trace(times, vmax, below=0, natoms=2000):
    return {"time": list(times), "vmax": list(vmax), "below": [below] * len(times), "natoms": [natoms] * len(times)}


def result(tmp_path, tr, end=None):
    """A hold's result of known make-up: the fixture's jam at the start, `end` (a dump) at the end."""
    return {"n": PARAMS["n"], "dt_over_tcoll": 0.14, "seconds": 1.0, "v_jam": PARAMS["v_jam"], "trace": tr,
            "start": str(DATA / "jam.dump"), "end": str(end or DATA / "jam.dump")}


def moved(tmp_path, disk_id, dy):
    """The fixture's jam with one disk moved up by dy [cm]."""
    lines = (DATA / "jam.dump").read_text().splitlines()
    head = lines.index(next(line for line in lines if line.startswith("ITEM: ATOMS")))
    cols = lines[head].split()[2:]
    for k in range(head + 1, len(lines)):
        f = lines[k].split()
        if int(f[0]) == disk_id:
            f[cols.index("y")] = f"{float(f[cols.index('y')]) + dy:g}"
            lines[k] = " ".join(f)
    out = tmp_path / "end.dump"
    out.write_text("\n".join(lines) + "\n")
    return out


def test_a_quiet_hold_that_keeps_its_arch_passes_and_each_fault_fails_it(tmp_path):
    v_jam, settle = PARAMS["v_jam"], PARAMS["jam_quiet_time"]
    t = np.linspace(0, 1.0, 101)
    quiet = np.where(t <= settle, 10 * v_jam, 0.1 * v_jam)  # a transient while settling is not judged
    assert verdict(result(tmp_path, trace(t, quiet)), PARAMS)["passed"]

    jitter = quiet.copy()
    jitter[-3] = 1.01 * v_jam
    v = verdict(result(tmp_path, trace(t, jitter)), PARAMS)
    assert not v["stays_jammed"] and not v["passed"] and v["keeps_arch"]

    v = verdict(result(tmp_path, trace(t, quiet, below=1)), PARAMS)
    assert not v["keeps_disks"] and not v["passed"]
    v = verdict(result(tmp_path, trace(t, quiet, natoms=1999)), PARAMS)
    assert v["lost"] == 1 and not v["passed"]

    arch = verdict(result(tmp_path, trace(t, quiet)), PARAMS)["arch_start"]
    broken = moved(tmp_path, arch[len(arch) // 2], 0.05)  # a middle disk of the arch lifted off its neighbours
    v = verdict(result(tmp_path, trace(t, quiet), broken), PARAMS)
    assert v["stays_jammed"] and v["keeps_disks"] and not v["keeps_arch"] and not v["passed"]


def test_the_published_jam_is_held_30_s_at_its_own_step(tmp_path):
    """LIGGGHTS holds the jam for 30 s of simulated time at published's step (fast14's 0.14 t_coll)."""
    cfg = load_config(Path(__file__).parent.parent / "config.yaml", "published")
    assert cfg["time"]["dt_over_tcoll"] == 0.14
    p = held_params(cfg, PARAMS["R"], PARAMS["seed"], cfg["time"]["dt_over_tcoll"])
    res = hold(p, frame_of(DATA / "jam.dump", 0), HOLD_SECONDS, tmp_path)
    assert res["trace"]["time"][-1] >= HOLD_SECONDS
    v = verdict(res, PARAMS)
    assert v["passed"], v


def test_the_speed_pages_section_on_the_step_is_what_the_committed_holds_and_the_physics_give():
    """docs/speed.md's generated section from docs/engines/heldjam.json (snakemake heldjam) and the
    calibrated damping at each step, which it computes again here without the engine."""
    page = (REPO / "docs" / "speed.md").read_text(encoding="utf-8")
    assert section(REPO / "docs" / "engines" / "heldjam.json", DATA, REPO / "config.yaml") in page
