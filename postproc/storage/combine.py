"""Concatenate per-run avalanche tables into one, refusing duplicated runs.

    python -m postproc.storage.combine A.csv B.csv ... --out ALL.csv
"""

from __future__ import annotations

import argparse
import sys

from postproc.base.avalanche_csv import TableError, read_tables, write_csv
from runfiles.avalanches import COLUMNS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("tables", nargs="+")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    try:
        table = read_tables(args.tables, COLUMNS)[COLUMNS]  # refuses an avalanche given twice
    except TableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    write_csv(table, args.out)
    print(f"{len(table)} avalanches from {table.groupby(['R', 'seed']).ngroups} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
