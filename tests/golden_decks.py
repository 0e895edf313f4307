"""SHA-256 of every rendered deck file of the presets, the cross-check scenes, the tap probe and the bare
overhead deck: a refactoring of templates or deck code must leave them byte-identical.

    python tests/golden_decks.py tests/data/golden_decks.json     (re)write the reference, after a
                                                                    change of the decks that is the point
"""

import hashlib
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from settings.config import load_config  # noqa: E402
from decks.params import derive  # noqa: E402
from decks.refdem import scenes as S  # noqa: E402
from decks.render import contact_tables, environment, render_files  # noqa: E402
from decks.tapprobe import probe_files  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PRESETS = ("paper", "fast", "quick", "fast14")


def digests() -> dict:
    out = {}

    def add(key, text):
        out[key] = hashlib.sha256(text.encode()).hexdigest()
    for preset in PRESETS:
        cfg = load_config(REPO / "config.yaml", preset)
        for R in (cfg["sweep"]["R"][0], cfg["sweep"]["R"][-1]):
            for name, text in render_files(derive(cfg, R, 3)).items():
                if name != "params.json":  # holds derived diagnostics that may grow; the deck files may not change
                    add(f"{preset}/{R}/{name}", text)
    p = derive(load_config(REPO / "config.yaml", "paper"), 3.6, 1)
    for sc in (S.disk_disk(p, p.v0), S.disk_wall(p, p.v0, 30), S.column(p, 5), S.pile(p)):
        for name, text in S.liggghts_files(sc, p).items():
            add(f"scene/{sc.name}/{name}", text)
    for name, text in probe_files(p, 10).items():
        add(f"probe/{name}", text)
    add("bare/in.silo", environment().get_template("bare.in.j2").render(p=p, ct=contact_tables(p), nsteps=1000))
    return out


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(json.dumps(digests(), indent=1, sort_keys=True) + "\n")
