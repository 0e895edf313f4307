"""The frozen predictions past the paper's range (docs/predictions.json, postproc.stats.predictions).

The committed file must be what it was before the first avalanche at its R was committed; the check is
exercised on a scratch git repository, where it must refuse a late file and a changed one.  The
predictions themselves are tested on synthetic geometric avalanches of a known power law."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from postproc.stats import models, predictions

ROOT = Path(__file__).resolve().parents[1]
HASH = "ab" * 32


def test_the_committed_predictions_were_frozen_before_their_data():
    assert predictions.frozen_problems(ROOT) == []


def test_the_committed_predictions_cover_every_model_and_R_past_the_fitted_range():
    pred = json.loads((ROOT / "docs" / "predictions.json").read_text())
    assert set(pred["models"]) == set(models.MODELS)
    assert pred["fit_range"][1] <= predictions.R_FIT_MAX
    for m, p in pred["models"].items():
        assert set(p["at"]) == set(pred["R"]), m
        for R, v in p["at"].items():
            assert float(R) > pred["fit_range"][1]
            lo95, hi95 = v["bands"]["95"]
            lo68, hi68 = v["bands"]["68"]
            assert 0 < lo95 <= lo68 < hi68 <= hi95, (m, R)


def _git(repo: Path, *args):
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True,
                   env={"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
                        "GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin"})


def _scratch(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    (repo / "data" / "pub" / "R4.50").mkdir(parents=True)
    (repo / "data" / "pub" / "dataset.json").write_text(json.dumps({"physics_hash": HASH}))
    (repo / "data" / "pub" / "R4.50" / "seed1.csv").write_text("R,size\n4.5,10\n")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "data at the paper's R")
    return repo


def _write_predictions(repo: Path, value: float):
    (repo / "docs" / "predictions.json").write_text(json.dumps({"physics_hash": HASH, "R": ["5.00"], "v": value}))


def _add_beyond(repo: Path, commit: bool):
    (repo / "data" / "pub" / "R5.00").mkdir()
    (repo / "data" / "pub" / "R5.00" / "seed2.csv").write_text("R,size\n5.0,10000\n")
    if commit:
        _git(repo, "add", ".")
        _git(repo, "commit", "-q", "-m", "data past the paper's R")


def test_predictions_committed_first_pass_and_a_later_change_is_refused(tmp_path):
    repo = _scratch(tmp_path)
    _write_predictions(repo, 1.0)
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "predictions")
    assert predictions.frozen_problems(repo) == []  # no data at 5.00 yet
    _add_beyond(repo, commit=False)
    assert predictions.frozen_problems(repo) == []
    _write_predictions(repo, 2.0)                   # changed while its data are uncommitted
    assert "differs from HEAD" in predictions.frozen_problems(repo)[0]
    _write_predictions(repo, 1.0)
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "data past the paper's R")
    assert predictions.frozen_problems(repo) == []
    _write_predictions(repo, 3.0)
    _git(repo, "commit", "-q", "-am", "refit the predictions")
    assert "never changed" in predictions.frozen_problems(repo)[0]


def test_predictions_committed_with_or_after_their_data_are_refused(tmp_path):
    repo = _scratch(tmp_path)
    _add_beyond(repo, commit=False)
    _write_predictions(repo, 1.0)
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "data and predictions together")
    assert "did not exist" in predictions.frozen_problems(repo)[0]


def test_data_of_another_physics_does_not_freeze_the_file(tmp_path):
    repo = _scratch(tmp_path)
    other = repo / "data" / "other"
    shutil.copytree(repo / "data" / "pub", other)
    (other / "dataset.json").write_text(json.dumps({"physics_hash": "cd" * 32}))
    (other / "R5.00").mkdir()
    (other / "R5.00" / "seed3.csv").write_text("R,size\n5.0,1\n")
    _write_predictions(repo, 1.0)
    assert predictions.frozen_problems(repo) == []


def _synthetic(theta, Rs, runs: int, per_run: int, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for R in Rs:
        mu = float(models.curve("power_law", theta, [R])[0])
        for s in range(runs):
            rows.append(pd.DataFrame({"R": R, "seed": s + 1, "index": np.arange(1, per_run + 1),
                                      "size": rng.geometric(1.0 / mu, per_run)}))
    return pd.concat(rows, ignore_index=True)


def test_a_known_power_law_is_predicted_within_its_band():
    truth = (math.log(3.8e5), 6.46, 7.98)       # published's fit: ⟨s⟩ ≈ 5,200 at R = 4.75
    table = _synthetic(truth, np.round(np.arange(3.4, 4.51, 0.1), 2), runs=4, per_run=75, seed=7)
    res = predictions.predict(table, R_at=(4.75, 5.0), n_boot=40, seed=3)
    for R in (4.75, 5.0):
        true_mu = float(models.curve("power_law", truth, [R])[0])
        pl = res["power_law"]["at"][f"{R:.2f}"]
        lo, hi = pl["bands"]["95"]
        assert lo < true_mu < hi, (R, lo, true_mu, hi)
        assert abs(predictions.deviation(pl, true_mu, 0.05 * true_mu)) < 2.5
    # the exponential cannot bend upwards: at 5.0 it falls short of a power law's ⟨s⟩ by many of its σ
    ex = res["exponential"]["at"]["5.00"]
    assert predictions.deviation(ex, float(models.curve("power_law", truth, [5.0])[0]), 0.0) > 3


def test_a_prediction_is_refused_once_its_data_exist(tmp_path):
    with pytest.raises(predictions.PredictionError, match="before its data"):
        predictions.fitted_range(pd.DataFrame({"R": [4.5, 5.0], "seed": [1, 1], "index": [1, 2],
                                                   "size": [3, 4]}))


def test_a_deviation_combines_the_measurement_with_the_bands_side_facing_it():
    pred = {"mean": 100.0, "bands": {"68": [80.0, 150.0]}}
    up = predictions.deviation(pred, 150.0, 0.0)
    assert up == pytest.approx(1.0)                       # at the band's upper edge: 1σ
    assert predictions.deviation(pred, 80.0, 0.0) == pytest.approx(-1.0)
    # a measurement error as large as the band's half (in ln) widens σ by √2
    sem = 150.0 * math.log(1.5)
    assert predictions.deviation(pred, 150.0, sem) == pytest.approx(1 / math.sqrt(2))
    with pytest.raises(predictions.PredictionError):
        predictions.deviation(pred, -1.0, 1.0)
