"""A data set's summary per R: avalanches, runs, the null probability, ⟨s⟩ [disks] and the cost in
core-hours, from its ledger (the ledger's summary.md).

    python -m postproc.stats.summary data/fast [--json] [--out summary.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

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
    lines = ["| R | avalanches | runs | null prob. | ⟨s⟩ ± s.e. | core-hours | core-s per avalanche |",
             "|---|---|---|---|---|---|---|"]
    for r in summ.itertuples():
        lines.append(f"| {r.R:.2f} | {r.n} | {r.n_runs} | {r.null_prob:.3f} ± {r.null_prob_err:.3f} | "
                     f"{r.mean:.1f} ± {r.sem:.1f} | {r.core_hours:.2f} | {r.core_s_per_avalanche:.1f} |")
    tot_n, tot_h = int(summ["n"].sum()), float(summ["core_hours"].sum())
    lines.append(f"| all | {tot_n} | {int(summ['n_runs'].sum())} | | | {tot_h:.2f} | |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ledgers", nargs="+", help="data set folders (data/<dataset>), of one physics")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--out", default=None, help="write the Markdown table here too")
    args = ap.parse_args(argv)
    try:
        table, records = load(args.ledgers)
    except LedgerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    summ = summary(table, records)
    print(summ.to_json(orient="records", indent=2) if args.json else markdown(summ))
    if args.out:
        write_text_atomic(Path(args.out), markdown(summ) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
