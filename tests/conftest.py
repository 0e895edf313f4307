import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
TINY_CONFIG = DATA / "tiny_config.yaml"
TINY_RUN = DATA / "tiny_run"


def snakemake_cmd(*args):
    import os
    import sys

    env = dict(os.environ, PYTHONPATH=str(REPO), PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), *args]
    return cmd, env


def snakemake(workdir, *args, check=True):
    import subprocess

    cmd, env = snakemake_cmd(*args)
    out = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    if check and out.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{out.stdout}\n{out.stderr}")
    return out


@pytest.fixture(scope="session")
def sweep(tmp_path_factory):
    """The tiny sweep run locally with the real Snakemake and LIGGGHTS."""
    work = tmp_path_factory.mktemp("sweep")
    shutil.copy(TINY_CONFIG, work / "config.yaml")
    snakemake(work, "--cores", "2")
    return work


@pytest.fixture
def tiny_run_copy(tmp_path):
    """A writable copy of the real tiny LIGGGHTS run."""
    dst = tmp_path / "run"
    shutil.copytree(TINY_RUN, dst)
    return dst


def copy_project(dst: Path) -> Path:
    """The tracked files of the project, and the project's virtual environment (linked)."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, files):
        src = REPO / name.decode()
        if src.is_file() and not name.startswith(b"data/"):
            target = dst / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(src.read_bytes())
            target.chmod(src.stat().st_mode)
    (dst / ".venv").symlink_to(REPO / ".venv")
    return dst


def seeded_campaign(stream: int, *args) -> list[str]:
    """The command of a campaign (`python -m campaign ARGS`) whose new runs take seeds from a fixed stream."""
    return [sys.executable, str(REPO / "tests" / "seeded_campaign.py"), str(stream), *args]
