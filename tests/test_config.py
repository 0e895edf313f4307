import copy
import math
from pathlib import Path

import pytest
import yaml

from settings.config import ConfigError, load_config, read_raw, resolve
from decks.params import derive

from conftest import REPO, TINY_CONFIG


@pytest.fixture
def raw():
    with open(REPO / "config.yaml") as fh:
        return yaml.safe_load(fh)


@pytest.mark.parametrize("preset", ["paper", "quick"])
def test_shipped_presets_are_valid(preset, raw):
    """load_config gives, key by key, the preset's value, else the top-level one, else the schema's default
    (merged here from the YAML files themselves), and derive runs on those values at every R of the preset."""
    with open(REPO / "schemas" / "config.schema.yaml") as fh:
        schema = yaml.safe_load(fh)
    over = raw["presets"][preset] or {}
    assert "base" not in over  # a shipped preset of its own: the preset's keys over the top level
    cfg = load_config(REPO / "config.yaml", preset)
    sections = [k for k in raw if k not in ("preset", "presets", "campaign", "roles")]  # not a run's parameters
    assert sorted(cfg) == sorted(sections + ["preset"]) and cfg["preset"] == preset
    for sec in sections:
        if "properties" not in schema["properties"][sec]:  # a scalar at the top level (engine)
            assert cfg[sec] == over.get(sec, raw[sec]), sec
            continue
        want = {}
        for key, sub in schema["properties"][sec]["properties"].items():
            if key in over.get(sec, {}):
                want[key] = over[sec][key]
            elif key in raw[sec]:
                want[key] = raw[sec][key]
            elif "default" in sub:
                want[key] = sub["default"]
        assert cfg[sec] == want, sec
    d, sigma = cfg["disks"]["d_ave"], cfg["disks"]["density"]
    for R in cfg["sweep"]["R"]:
        p = derive(cfg, R, 1)
        assert (p.preset, p.R, p.n, p.width, p.kn, p.friction, p.restitution) == \
            (preset, R, cfg["disks"]["n"], cfg["silo"]["width"], cfg["contact"]["kn"], cfg["contact"]["friction"],
             cfg["contact"]["restitution"])
        assert p.hole == pytest.approx(R * d, rel=1e-15) and p.avalanches == cfg["sweep"]["avalanches"]
        t_coll = math.pi * math.sqrt(sigma * math.pi * d**2 / 4 / cfg["contact"]["kn"])
        assert p.dt == pytest.approx(cfg["time"]["dt_over_tcoll"] * t_coll, rel=1e-11)


def test_paper_preset_has_the_papers_parameters():
    cfg = load_config(REPO / "config.yaml", "paper")
    assert cfg["disks"] == {"n": 2000, "d_ave": 0.5, "delta_d": 0.05, "density": 0.8, "size_classes": 8}
    assert cfg["contact"]["kn"] == 4e6 and cfg["contact"]["friction"] == 0.5 and cfg["contact"]["restitution"] == 0.9
    assert cfg["silo"] == {"width": 15.0, "gravity": 981.0}
    assert cfg["time"]["dt_over_tcoll"] == 0.01
    p = cfg["protocol"]
    assert (p["jam_c"], p["tap_amplitude"], p["tap_frequency"], p["reinject_below"], p["reinject_above"]) == (8, 0.6, 8.0, 1.3, 5.5)
    assert cfg["sweep"]["R"][0] == 3.4 and cfg["sweep"]["R"][-1] == 4.5 and len(cfg["sweep"]["R"]) == 12


def test_test_config_is_valid():
    assert load_config(TINY_CONFIG)["preset"] == "tiny"


def test_typo_in_a_section_names_the_key(raw):
    raw["contact"]["frition"] = 0.5
    with pytest.raises(ConfigError, match=r"unknown key\(s\) 'frition' in contact"):
        resolve(raw)


def test_typo_in_a_preset_names_the_preset(raw):
    raw["presets"]["quick"]["disks"]["nn"] = 3
    with pytest.raises(ConfigError, match=r"unknown key\(s\) 'nn' in presets.quick.disks"):
        resolve(raw, "quick")


def test_unknown_top_level_key(raw):
    raw["sweeep"] = {}
    with pytest.raises(ConfigError, match="sweeep"):
        resolve(raw)


def test_wrong_type(raw):
    raw["disks"]["n"] = "many"
    with pytest.raises(ConfigError, match=r"disks.n = 'many'.*not of type 'integer'"):
        resolve(raw)


def test_non_positive_value(raw):
    raw["contact"]["kn"] = -1.0
    with pytest.raises(ConfigError, match=r"contact.kn = -1.0"):
        resolve(raw)


def test_unknown_preset(raw):
    with pytest.raises(ConfigError, match="preset = 'fastest' is not an entry of presets"):
        resolve(raw, "fastest")


def test_missing_keys_take_schema_defaults(raw):
    del raw["disks"]["size_classes"]
    assert resolve(raw, "paper")["disks"]["size_classes"] == 8


def test_hole_wider_than_silo_is_refused():
    cfg = load_config(REPO / "config.yaml", "paper")
    with pytest.raises(ConfigError, match=r"sweep.R = 29.*does not fit in silo.width = 15"):
        derive(cfg, 29.0, 1)


def test_hole_narrower_than_a_disk_is_refused():
    cfg = load_config(REPO / "config.yaml", "paper")
    with pytest.raises(ConfigError, match="narrower than the smallest disk"):
        derive(cfg, 0.5, 1)


def test_too_few_disks_for_one_layer():
    cfg = load_config(REPO / "config.yaml", "paper")
    cfg = copy.deepcopy(cfg)
    cfg["disks"]["n"] = 5
    with pytest.raises(ConfigError, match=r"disks.n = 5 does not fill one layer"):
        derive(cfg, 3.6, 1)


def test_polydispersity_beyond_the_mean_is_refused():
    cfg = copy.deepcopy(load_config(REPO / "config.yaml", "paper"))
    cfg["disks"]["delta_d"] = 0.6
    with pytest.raises(ConfigError, match="disks.delta_d"):
        derive(cfg, 3.6, 1)


def test_unstable_time_step_is_refused():
    cfg = copy.deepcopy(load_config(REPO / "config.yaml", "paper"))
    cfg["time"]["dt_over_tcoll"] = 0.5
    with pytest.raises(ConfigError, match=r"time.dt_over_tcoll = 0.5: .*stability limit"):
        derive(cfg, 3.6, 1)
    cfg["time"]["dt_over_tcoll"] = 0.3  # below 2/ω_max = 0.405 t_coll, but collisions gain energy there
    with pytest.raises(ConfigError, match=r"0.74 of the velocity-Verlet stability limit .* can gain energy"):
        derive(cfg, 3.6, 1)
    cfg["time"]["dt_over_tcoll"] = 0.14  # below 0.35 of the limit
    derive(cfg, 3.6, 1)


def test_string_leaves_are_coerced_by_the_schema_and_bad_ones_named(raw):
    from settings.config import coerce_config
    raw["sweep"] = {"R": ["3.6", "3.7"], "seeds": ["1"], "avalanches": "10"}
    raw["time"] = {"calibrate_damping": "true", "dt_over_tcoll": "0.05"}
    raw["presets"]["quick"]["disks"]["n"] = "310"
    c = coerce_config(raw)
    assert c["sweep"] == {"R": [3.6, 3.7], "seeds": [1], "avalanches": 10}
    assert c["time"] == {"calibrate_damping": True, "dt_over_tcoll": 0.05} and c["presets"]["quick"]["disks"]["n"] == 310
    assert resolve(c, "paper")["sweep"]["R"] == [3.6, 3.7]
    raw["sweep"]["seeds"] = ["1.5"]
    with pytest.raises(ConfigError, match=r"sweep.seeds\[0\] = '1.5' is not integer"):
        coerce_config(raw)


def test_the_notes_name_every_top_level_value_a_preset_replaces(raw):
    from settings.config import shadowed
    notes = shadowed(raw, "quick")
    assert any("disks.n = 300; the top-level 2000 is not used" in n for n in notes)
    assert not shadowed(raw, "paper")
    raw["silo"]["width"] = 5.0  # the same value as the preset's: nothing is hidden
    assert not any("silo.width" in n for n in shadowed(raw, "quick"))


def test_a_variant_preset_is_its_base_plus_its_own_change():
    raw = read_raw(REPO / "config.yaml")
    fast, variant = resolve(raw, "fast"), resolve(raw, "fast_N1000")
    assert variant["disks"]["n"] == 1000 and fast["disks"]["n"] == 2000
    assert variant["time"] == fast["time"] and variant["time"]["dt_over_tcoll"] == 0.1
    assert {k: v for k, v in variant.items() if k not in ("disks", "preset")} == \
        {k: v for k, v in fast.items() if k not in ("disks", "preset")}
    # a chain of two: the nearer preset wins
    raw["presets"]["v2"] = {"base": "fast_N1000", "disks": {"n": 500}, "contact": {"friction": 0.25}}
    v2 = resolve(raw, "v2")
    assert v2["disks"]["n"] == 500 and v2["contact"]["friction"] == 0.25 and v2["time"]["dt_over_tcoll"] == 0.1


def test_a_base_that_is_missing_or_a_cycle_is_refused():
    raw = read_raw(REPO / "config.yaml")
    raw["presets"]["v"] = {"base": "fsat", "disks": {"n": 500}}
    with pytest.raises(ConfigError, match=r"presets.v.base = 'fsat' is not an entry of presets"):
        resolve(raw, "v")
    raw["presets"]["v"] = {"base": "w"}
    raw["presets"]["w"] = {"base": "v"}
    with pytest.raises(ConfigError, match=r"v -> w -> v is a cycle"):
        resolve(raw, "v")


def test_every_shipped_preset_derives_and_has_a_campaign_plan():
    raw = read_raw(REPO / "config.yaml")
    plans = raw["campaign"]["plans"]
    for name in raw["presets"]:
        cfg = resolve(raw, name)
        derive(cfg, cfg["sweep"]["R"][0], 1)  # refuses an unstable step, an impossible silo
        assert name in plans, f"preset {name} has no campaign plan"


def test_a_plan_may_name_its_ledger_folder_and_the_command_line_overrides_it():
    from campaign.plan import load_plan
    raw = read_raw(REPO / "config.yaml")
    raw["campaign"]["plans"]["quick"] = {"R": [2.6], "target": 5, "dataset": "quick_elsewhere"}
    assert load_plan(raw, "quick")[0].dataset == "quick_elsewhere"
    assert load_plan(raw, "quick", "mine")[0].dataset == "mine"
    del raw["campaign"]["plans"]["quick"]["dataset"]
    assert load_plan(raw, "quick")[0].dataset == "quick"
    raw["campaign"]["plans"]["quick"]["dataset"] = "../outside"
    with pytest.raises(ConfigError, match="dataset"):
        load_plan(raw, "quick")


def _config_with_a_second_plan_into_published(tmp_path) -> Path:
    """config.yaml with a plan `published_more` that fills published's data set."""
    raw = read_raw(REPO / "config.yaml")
    raw["presets"]["published_more"] = {"base": "published"}
    raw["campaign"]["plans"]["published_more"] = {"R": [3.4], "target": 5, "dataset": "published"}
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def test_a_queue_of_two_plans_that_fill_one_data_set_is_refused(tmp_path, capsys):
    from campaign.__main__ import main
    cfg = _config_with_a_second_plan_into_published(tmp_path)
    assert main(["--hours", "0.01", "--config", str(cfg), "--preset", "published_more", "published"]) == 2
    assert "fill one data set twice (published)" in capsys.readouterr().err


def test_a_plan_that_fills_another_presets_data_set_keeps_its_own_journal(tmp_path):
    from campaign.driver import state_dir
    from campaign.plan import load_plan
    raw = read_raw(_config_with_a_second_plan_into_published(tmp_path))
    own, shared = load_plan(raw, "published")[0], load_plan(raw, "published_more")[0]
    assert own.dataset == shared.dataset == "published"
    assert state_dir(tmp_path, own) == tmp_path / "results" / "campaign" / "published"
    assert state_dir(tmp_path, shared) == tmp_path / "results" / "campaign" / "published@published_more"
    # the seeds of the other preset's journal into the same data set are not drawn again
    from campaign.driver import Campaign
    _, cfg = load_plan(raw, "published_more")
    c = Campaign(plan=shared, cfg=cfg, workdir=tmp_path, ledger=tmp_path / "data" / shared.dataset, jobs=1, hours=0.01)
    other = state_dir(tmp_path, own) / "chains.tsv"
    other.parent.mkdir(parents=True)
    other.write_text("3.40\t123456789\n")
    assert 123456789 in c.used_seeds()


def test_the_roles_the_pages_are_built_around_are_config_yamls():
    """roles names the stated physics, its validation, the variants' base and the best point; each is a
    preset of config.yaml, a missing one takes the schema's default, and an unknown key is refused."""
    from settings import config as C

    raw = read_raw(REPO / "config.yaml")
    assert C.roles(raw) == C.ROLES and set(C.ROLES.values()) <= set(raw["presets"])
    assert (C.STATED, C.VALIDATION, C.VARIANTS_BASE, C.BEST) == tuple(raw["roles"][k] for k in
                                                                       ("stated", "validation", "variants_base", "best"))
    assert C.roles({"roles": {"stated": "mine"}})["stated"] == "mine"
    assert C.roles({})["best"] == C.load_schema()["properties"]["roles"]["properties"]["best"]["default"]
    with pytest.raises(ConfigError, match="roles"):
        C.roles({"roles": {"statd": "fast14"}})
