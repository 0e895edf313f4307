"""A data set's summary per R: avalanches, runs, the null probability, ⟨s⟩ [disks] and the cost in
core-hours, from its ledger (the ledger's summary.md).

    python -m postproc.stats.summary data/fast [--json] [--out summary.md]
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from postproc.base.formatting import ledgers_command, md, refuses
from postproc.stats.statistics import per_R
from postproc.storage.ledger import LedgerError, load
from runfiles.atomic import write_text_atomic


def summary(table: pd.DataFrame, records: list[dict]) -> pd.DataFrame:
    """Per R: avalanches, runs, null probability (statistics.per_R: with the error of postproc.stats.nulls, as the
    results pages give it), ⟨s⟩ ± s.e., core-hours, core-seconds per avalanche."""
    stats = per_R(table)
    cost = pd.DataFrame(records).groupby("R").agg(core_seconds=("core_seconds", "sum"),
                                                  simulated_time_s=("simulated_time_s", "sum")).reset_index()
    stats["R_key"] = stats["R"].round(6)
    cost["R_key"] = cost["R"].round(6)
    out = stats.merge(cost.drop(columns="R"), on="R_key", how="left").drop(columns="R_key")
    out["core_hours"] = out["core_seconds"] / 3600.0
    out["core_s_per_avalanche"] = out["core_seconds"] / out["n"]
    return out


def markdown(summ: pd.DataFrame) -> str:
    rows = [[f"{r.R:.2f}", str(r.n), str(r.n_runs), f"{r.null_prob:.3f} ± {r.null_prob_err:.3f}", f"{r.mean:.1f} ± {r.sem:.1f}",
             f"{r.core_hours:.2f}", f"{r.core_s_per_avalanche:.1f}"] for r in summ.itertuples()]
    rows.append(["all", str(int(summ["n"].sum())), str(int(summ["n_runs"].sum())), "", "", f"{summ['core_hours'].sum():.2f}", ""])
    return "\n".join(md(["R", "avalanches", "runs", "null prob.", "⟨s⟩ ± s.e.", "core-hours", "core-s per avalanche"], rows))


@refuses(LedgerError)
def main(argv=None) -> int:
    ap = ledgers_command(__doc__)
    ap.add_argument("--out", default=None, help="write the Markdown table here too")
    args = ap.parse_args(argv)
    summ = summary(*load(args.ledgers))
    print(summ.to_json(orient="records", indent=2) if args.json else markdown(summ))
    if args.out:
        write_text_atomic(Path(args.out), markdown(summ) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
