"""The ledger committed in data/: every data set is whole, and its preset still renders its physics.

A change to the templates, the decks or a preset that alters the physics of a preset with committed
runs fails here, before a campaign refuses to add to that data set on some machine: such a change
belongs in a new preset (or a new data set with --dataset), and the old data set stays as it is.
A data set whose preset's physics moved on on purpose is listed in RETIRED with the reason.
"""

import json
import re

import pytest

from settings.config import load_config, read_raw, with_defaults
from decks.provenance import physics_hash, physics_record
from postproc.storage import ledger as L
from postproc.stats.search import dataset_config

from conftest import REPO, copy_project

LEDGERS = sorted(p.parent for p in (REPO / "data").glob("*/dataset.json"))
RETIRED: dict[str, str] = {}  # data set name -> why its preset no longer renders its physics


def test_the_repository_holds_the_campaigns_data_sets():
    names = {p.name for p in LEDGERS}
    assert {"fast14", "fast", "paper"} <= names, names


@pytest.mark.parametrize("ledger", LEDGERS, ids=[p.name for p in LEDGERS])
def test_a_committed_data_set_passes_the_ledger_check(ledger):
    assert L.check([ledger]) == []


@pytest.mark.parametrize("ledger", [p for p in LEDGERS if p.name not in RETIRED], ids=lambda p: p.name)
def test_a_committed_data_set_is_still_the_physics_of_its_preset(ledger):
    ds = json.loads((ledger / L.DATASET_FILE).read_text())
    now = physics_hash(load_config(preset=ds["preset"]))  # with the version line of the preset's own engine
    assert now == ds["physics_hash"], (
        f"{ledger.name}: preset {ds['preset']!r} now renders physics {now[:12]}, its committed runs have "
        f"{ds['physics_hash'][:12]}: give the changed physics a new preset (or list the data set in RETIRED)")


@pytest.mark.parametrize("ledger", LEDGERS, ids=[p.name for p in LEDGERS])
def test_a_data_set_is_analysed_with_the_physics_it_recorded(ledger):
    """Its preset's config, or for a retired data set its preset with the recorded physics in its place:
    either way the physics hash of what the analysis reads is the data set's."""
    ds = json.loads((ledger / L.DATASET_FILE).read_text())
    cfg, moved_on = dataset_config(read_raw(REPO / "config.yaml"), ledger)
    assert moved_on == (ledger.name in RETIRED)
    assert physics_hash(cfg, ds["liggghts_version"]) == ds["physics_hash"]


def test_each_physics_has_one_preset_name_and_each_plan_fills_its_own_data_set():
    """One name, one physics: no two presets of config.yaml render the same physics hash (a second name
    would be a second data set of one physics), and no plan writes into a data set named otherwise."""
    from campaign.plan import load_plan

    raw = read_raw(REPO / "config.yaml")
    by_hash: dict[str, list[str]] = {}
    for name in raw["presets"]:
        by_hash.setdefault(physics_hash(load_config(preset=name)), []).append(name)
    twins = [names for names in by_hash.values() if len(names) > 1]
    assert twins == [], f"presets that render one physics under several names: {twins}"
    assert {name: load_plan(raw, name)[0].dataset for name in raw["campaign"]["plans"]} == \
        {name: name for name in raw["campaign"]["plans"]}


def test_a_data_set_whose_preset_moved_on_is_nobodys_variant(tmp_path):
    """`snakemake variants` sets each variant against its base by the preset its dataset.json names;
    a data set whose preset now renders other physics (here fast14_kn2e6_wmu1's, its preset's wall
    friction moved) is not a variant of what that preset is now."""
    import shutil
    import subprocess
    import sys

    import yaml

    work = copy_project(tmp_path / "w")
    shutil.copytree(REPO / "data", work / "data")
    raw = read_raw(work / "config.yaml")
    raw["presets"]["fast14_kn2e6_wmu1"]["contact"]["wall_friction"] = 0.9
    (work / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    out = subprocess.run([sys.executable, "-m", "snakemake", "-n", "variants"], cwd=work, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    targets = set(re.findall(r"results/variants/([A-Za-z0-9_.]+)\.md", out.stdout + out.stderr))
    assert {"fast", "fast14"} <= targets, targets
    assert "data/fast14_kn2e6_wmu1" not in out.stdout + out.stderr


@pytest.mark.parametrize("name", sorted(RETIRED) + ["fast14"])
def test_a_ledgers_report_is_headed_by_the_physics_its_runs_record_not_what_its_preset_renders_now(name):
    from postproc.pages.report import ledger_about, render
    ledger = REPO / "data" / name
    ds = json.loads((ledger / L.DATASET_FILE).read_text())
    title, about = ledger_about(ledger, read_raw(REPO / "config.yaml"))
    assert title == f"ledger `{name}`"
    assert f"κ = {ds['physics']['contact']['kn']:g} dyn/cm" in about[0]
    assert ("now renders other physics" in about[0]) == (name in RETIRED)
    fits = {"per_R": [], "models": {"power_law": {"wls": {}}, "exponential": {"wls": {}}},
            "paper": {"power_law": {}, "exponential": {}}}
    page = render(fits, ds["preset"], "figures", title=title, about=about)
    assert page.startswith(f"# silo-jamming report ({title})\n\n{about[0]}\n")


def test_a_ledger_whose_preset_is_gone_says_so_and_a_missing_record_is_an_error(tmp_path):
    from postproc.pages.report import ledger_about, main
    raw = read_raw(REPO / "config.yaml")
    del raw["presets"]["fast14_kn2e6_wmu1"]
    _, about = ledger_about(REPO / "data" / "fast14_kn2e6_wmu1", raw)
    assert "Preset `fast14_kn2e6_wmu1` is no longer in the config" in about[0] and "κ = 2e+06 dyn/cm" in about[0]
    fits = tmp_path / "fits.json"
    fits.write_text("{}")
    rc = main(["--fits", str(fits), "--dataset", str(tmp_path / "nothing"), "--figures", str(tmp_path),
               "--out", str(tmp_path / "report.md")])
    assert rc == 1 and not (tmp_path / "report.md").exists()
