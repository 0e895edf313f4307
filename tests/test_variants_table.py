"""The variants' table (postproc.stats.variants) on synthetic tables of known truth."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from postproc.stats.beverloo import rate_with_tap_and_quiet
from postproc.stats.variants import base_row, figure, markdown, row


def table(mean, n_runs, per_run, rate, R=3.6, null=0.05, seed=0):
    """Runs of geometric sizes (non-null mean `mean`), each avalanche lasting size/rate seconds."""
    rng = np.random.default_rng(seed)
    rows = []
    for run in range(n_runs):
        s = rng.geometric(1.0 / mean, per_run)
        s[rng.random(per_run) < null] = 0
        t = 0.0
        for k, v in enumerate(s):
            d = v / rate if v else 0.1
            rows.append((R, 100 + run, k + 1, int(v), t, t + d, v == 0))
            t += d
    return pd.DataFrame(rows, columns=["R", "seed", "index", "size", "start", "end", "null"])


def records(tab, core_s_per_avalanche):
    return [{"R": 3.6, "avalanches": int(len(g)), "core_seconds": core_s_per_avalanche * len(g)}
            for _, g in tab.groupby("seed")]


def test_the_rate_is_disks_per_second_of_avalanche():
    tab = table(40, 3, 100, rate=80.0, seed=1)
    rate, err = rate_with_tap_and_quiet(tab)
    assert rate == pytest.approx(80.0, rel=1e-9) and err < 1e-6


def test_a_larger_mean_is_flagged_and_an_equal_one_is_not(tmp_path):
    base = table(50, 4, 250, rate=75.0, seed=2)
    big, same = table(70, 4, 200, rate=60.0, seed=3), table(50, 4, 200, rate=75.0, seed=4)
    b = base_row("fast", base, records(base, 5.0), 3.6)
    r_big = row("fast_kn4e5", big, records(big, 2.0), base, 3.6)
    r_same = row("fast_N1000", same, records(same, 2.5), base, 3.6)
    assert r_big["beyond_2sigma"] and r_big["ratio"] == pytest.approx(1.4, rel=0.1)
    assert not r_same["beyond_2sigma"] and abs(r_same["ratio"] - 1) < 2 * r_same["ratio_err"]
    assert r_same["core_s_per_avalanche"] == pytest.approx(2.5) and b["core_s_per_avalanche"] == pytest.approx(5.0)
    assert r_big["rate_with_tap_and_quiet"] == pytest.approx(60.0, rel=1e-9)
    missing = {"variant": "fast_hyst", "R": 3.6, "missing": True}
    plain = json.loads(json.dumps([b, r_big, r_same, missing]))  # `--json` prints the rows as they are
    assert plain[1]["beyond_2sigma"] is True and plain[2]["beyond_2sigma"] is False
    assert plain[1]["mean"] == pytest.approx(big.loc[big["size"] > 0, "size"].mean(), rel=1e-12)
    text = markdown([b, r_big, r_same, missing])
    assert "| fast_hyst | none yet |" in text and " **" in text.split("fast_kn4e5")[1].split("\n")[0]
    figure([b, r_big, r_same, missing], tmp_path / "v.png")
    assert (tmp_path / "v.png").stat().st_size > 10_000
    assert math.isnan(b["anderson_darling_p"]) and r_big["anderson_darling_p"] < 0.05


def write_dump(path, x, y, r):
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ATOMS", str(len(x)), "ITEM: BOX BOUNDS ff ff pp",
             "-10 10", "-10 10", "-1 1", "ITEM: ATOMS id type radius x y vx vy omegaz"]
    lines += [f"{i + 1} 1 {ri} {xi} {yi} 0 0 0" for i, (xi, yi, ri) in enumerate(zip(x, y, r))]
    path.write_text("\n".join(lines) + "\n")


def test_the_packing_near_the_opening_of_known_configurations(tmp_path):
    from postproc.frames.packing import orifice_packing

    # one disk of radius 0.3 on the opening's centre: half of it lies in the half disk of radius 1
    write_dump(tmp_path / "one.dump", [0.0], [0.0], [0.3])
    assert orifice_packing([tmp_path / "one.dump"], hole=1.0)["mean"] == pytest.approx(0.09, rel=0.03)
    # a triangular lattice of touching disks covers π/(2√3) of the plane
    r, rows = 0.1, []  # ten grid points per disk radius, as the silo's disks on its grid (14)
    for j in range(-16, 16):
        for i in range(-16, 16):
            rows.append((2 * r * (i + 0.5 * (j % 2)), math.sqrt(3) * r * j))
    x, y = np.array(rows).T
    write_dump(tmp_path / "lattice.dump", x, y, np.full(len(x), r))
    res = orifice_packing([tmp_path / "lattice.dump", tmp_path / "one.dump"], hole=1.0)
    assert res["jams"] == 2
    lat = orifice_packing([tmp_path / "lattice.dump"], hole=1.0)["mean"]
    assert lat == pytest.approx(math.pi / (2 * math.sqrt(3)), abs=0.01)


def test_snakemake_variants_sets_each_variant_ledger_against_its_base(tmp_path):
    """On two committed ledgers, `fast` and its variant `fast_gt0`, alone in the copy; `paper`, declared a
    variant of `fast` in the copy's config although its runs are other physics, is left out."""
    import shutil
    import yaml

    from conftest import REPO, copy_project, snakemake

    work = copy_project(tmp_path / "proj")
    for name in ("fast", "fast_gt0", "paper"):
        shutil.copytree(REPO / "data" / name, work / "data" / name)
    cfg = yaml.safe_load((work / "config.yaml").read_text())
    cfg["presets"]["paper"] = {"base": "fast"}
    (work / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True))
    snakemake(work, "--cores", "1", "variants")
    table = (work / "results" / "variants" / "fast.md").read_text()
    assert "| paper " not in table, table
    rows = [line for line in table.splitlines() if line.startswith("| fast (base)") or line.startswith("| fast_gt0 ")]
    assert len(rows) == 2, table
    assert (work / "results" / "variants" / "fast.png").stat().st_size > 10_000
    # the scans of analysis.variant_scans: here no variant changes κ or N alone, and the scan says so
    scan = (work / "results" / "variants" / "fast" / "scan_contact.kn.md").read_text()
    assert "a scan needs 2" in scan and "fast_gt0 (differs in" in scan, scan
