"""Write the results pages, their figures and the README's block from the committed ledger:

    python -m postproc.pages [--data data] [--config config.yaml] [--docs docs]
        [--readme-source README.in.md --readme README.md]
        [--engines docs/engines/table.csv] [--flow-figure docs/flow_fast14.png]
        [--figures fast14=results/ledger/fast14/figures ...] [--beyond docs/beyond.json]

The README is written whole from its hand-written source, README.in.md, with the results block filled
in, so that the docs rule can declare it as an output.  Every input is read and every page built before
anything is written; then every file is written next to its place and all are renamed into place
together (runfiles.atomic.write_together), so that a failure leaves the old files, not a mixed set.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from runfiles.atomic import write_together
from settings.config import read_raw

from postproc.pages import figures as F
from postproc.stats import beverloo as B
from postproc.stats.search import STATED
from postproc.storage.ledger import LedgerError
from .assemble import REPRO_FIGURE, build, figure_names, readme_of


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="data", help="folder of the ledgers (default data/)")
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--docs", help="write the pages under this folder (docs/)")
    ap.add_argument("--readme-source", help="the hand-written README with an empty results block (README.in.md)")
    ap.add_argument("--readme", help="write the README here (README.md): --readme-source with its block filled in")
    ap.add_argument("--engines", help="the committed engines benchmark's table.csv (docs/engines/table.csv)")
    ap.add_argument("--flow-figure", help=f"write {STATED}'s flow rate against R with its fits here")
    ap.add_argument("--figures", action="append", default=[], metavar="DATASET=FOLDER",
                    help="copy a data set's ledger figures (results/ledger/<it>/figures) into --docs as the paper's "
                         "Figs. 1-4 (fig1_<it>.png ...)")
    ap.add_argument("--beyond", help="the verdict past the paper's range (docs/beyond.json, written by "
                                     "postproc.pages.verdict --summary), said after the answer")
    args = ap.parse_args(argv)
    try:
        copies = {}  # every figure is read before anything is written
        for spec in args.figures:
            dataset, sep, folder = spec.partition("=")
            if not sep:
                raise ValueError(f"--figures {spec}: expected DATASET=FOLDER")
            for src, shown in figure_names(dataset).items():
                copies[shown] = (Path(folder) / src).read_bytes()
        beyond = None
        if args.beyond:
            try:
                beyond = json.loads(Path(args.beyond).read_text(encoding="utf-8"))
            except json.JSONDecodeError as exc:
                raise ValueError(f"{args.beyond}: not JSON ({exc})") from None
        pages, block, flows, repro = build(Path(args.data), read_raw(args.config),
                                           Path(args.engines) if args.engines else None, beyond)
        if bool(args.readme) != bool(args.readme_source):
            raise ValueError("--readme and --readme-source go together")
        if args.readme:
            readme = readme_of(Path(args.readme_source).read_text(encoding="utf-8"), block, args.readme_source)
        writers = {}  # every output, written together once all are made (runfiles.atomic.write_together)
        if args.flow_figure:
            if not isinstance(flows.get(STATED), dict):
                raise LedgerError(f"--flow-figure: {STATED} has no flow-rate fit ({flows.get(STATED, 'too few hole sizes')})")
            writers[Path(args.flow_figure)] = lambda tmp: B.figure(flows[STATED], tmp)
        if args.docs:
            docs = Path(args.docs)
            if repro is not None:
                writers[docs / REPRO_FIGURE] = lambda tmp: F.reproduction_figure(*repro, tmp)
            for shown, data in copies.items():
                writers[docs / shown] = lambda tmp, data=data: Path(tmp).write_bytes(data)
            for name, text in pages.items():
                writers[docs / name] = lambda tmp, text=text: Path(tmp).write_text(text, encoding="utf-8")
        if args.readme:
            writers[Path(args.readme)] = lambda tmp: Path(tmp).write_text(readme, encoding="utf-8")
        write_together(writers)
    except (LedgerError, ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if not args.docs and not args.readme:
        for name, text in pages.items():
            print(f"<!-- {name} -->\n{text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
