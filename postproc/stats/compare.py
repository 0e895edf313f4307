"""Do two data sets give the same avalanches at one R?  (E.g. the `fast` preset against `paper`.)

    python -m postproc.stats.compare data/fast data/paper --R 3.6 [--json] [--block 10]

A is the candidate, B the reference.  Reported, with the counts:
- ⟨s⟩_A/⟨s⟩_B over non-null avalanches, with its error two ways: from the standard errors
  (independent avalanches) and from a block bootstrap that resamples blocks of `--block`
  consecutive avalanches of each run (avalanches of one run are correlated: nulls cluster);
  the larger is used;
- the null-avalanche probabilities, each with the larger of its binomial error and a block-bootstrap
  one (nulls cluster within a run), their difference in σ, and Fisher's exact test of their
  equality (which takes the avalanches as independent);
- the size distributions (non-null): Anderson–Darling k-sample (handles the ties of integer
  sizes), Kolmogorov–Smirnov (conservative with ties), and a permutation test of the difference
  of the means;
- the power: the smallest |ratio − 1| these counts detect with 80 % probability at the 5 % level,
  (1.96 + 0.84) σ_ratio.

The verdict `agree` needs |ratio − 1| ≤ 2 σ_ratio, and neither the Anderson–Darling nor the
permutation test rejecting at 5 %.  Agreement is only as strong as the power says.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from scipy import stats

from postproc.base.binomial import binomial_error
from postproc.base.bootstrap import block_sizes, resampled_sums
from postproc.stats.nulls import null_error_of_blocks, null_probability
from postproc.storage.ledger import LedgerError, load

Z_POWER = 1.96 + 0.8416  # two-sided 5 % test, 80 % power


def _sizes_at(table, R: float):
    sub = table[np.isclose(table["R"], R)]
    if not len(sub):
        raise LedgerError(f"no avalanches at R = {R}")
    return sub


def _boot_means(blocks, rng, n_boot: int) -> np.ndarray:
    """Bootstrap ⟨s⟩ (non-null) of resampled blocks."""
    sums = np.array([b[b > 0].sum() for b in blocks], dtype=float)
    counts = np.array([(b > 0).sum() for b in blocks], dtype=float)
    s, c = resampled_sums(rng, n_boot, sums, counts)
    return s / np.maximum(c, 1)


def block_replicates(sub, rng, n_boot: int, block: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """(null probability, ⟨s⟩ of the non-null) of `n_boot` block-bootstrap resamples of one data set at one R,
    both from the same resampled blocks, so that what they share is kept."""
    blocks = block_sizes(sub, block)
    nulls = np.array([(b == 0).sum() for b in blocks], dtype=float)
    sizes = np.array([len(b) for b in blocks], dtype=float)
    sums = np.array([b[b > 0].sum() for b in blocks], dtype=float)
    k, n, s = resampled_sums(rng, n_boot, nulls, sizes, sums)
    return k / n, s / np.maximum(n - k, 1)


def null_clustering(sub, n_boot: int = 4000, seed: int = 1) -> dict:
    """How nulls follow nulls in one data set at one R.  Of the pairs of consecutive avalanches of a run,
    P(null after a null) against P(null after a non-null) (equal when nulls come independently), their
    difference, and each run's longest run of nulls.  Errors: the larger of the binomial one and a block
    bootstrap whose blocks of consecutive avalanches are twice the longest run of nulls (at least 10), so
    that a block holds a whole cluster; the difference's from the same resamples."""
    runs = [run["size"].to_numpy() == 0 for _, run in sub.sort_values(["seed", "index"]).groupby("seed")]
    longest = []
    for null in runs:
        streak = best = 0
        for x in null:
            streak = streak + 1 if x else 0
            best = max(best, streak)
        longest.append(best)
    block = max(10, 2 * max(longest, default=0))
    # per block: (pairs after a null, nulls among them, pairs after a non-null, nulls among them); a block's
    # pairs include the one that crosses into the next block of its run, so each pair counts once
    counts = []
    for null in runs:
        for i in range(0, len(null) - 1, block):
            b = null[i:i + block + 1]
            first, second = b[:-1], b[1:]
            counts.append((first.sum(), (first & second).sum(), (~first).sum(), (~first & second).sum()))
    c = np.array(counts, dtype=float).reshape(-1, 4)
    tot = c.sum(axis=0)
    out = {"firsts": int(tot[0]), "repeats": int(tot[1]), "others": int(tot[2]), "others_then_null": int(tot[3]),
           "longest": longest, "block": block}
    if not tot[0] or not tot[2]:
        return out
    p, q = float(tot[1] / tot[0]), float(tot[3] / tot[2])
    s, = resampled_sums(np.random.default_rng(seed), n_boot, c)
    ok = (s[:, 0] > 0) & (s[:, 2] > 0)
    bp, bq = s[ok, 1] / s[ok, 0], s[ok, 3] / s[ok, 2]
    binom_p, binom_q = binomial_error(p, tot[0]), binomial_error(q, tot[2])
    boot = (lambda x: float(np.std(x, ddof=1)) if len(x) > 1 else 0.0)
    out.update(p=p, err=max(binom_p, boot(bp)), err_binomial=binom_p, err_block_bootstrap=boot(bp),
               p_other=q, err_other=max(binom_q, boot(bq)),
               diff=p - q, diff_err=max(math.hypot(binom_p, binom_q), boot(bp - bq)))
    return out


def block_mean_error(sub, block: int = 10, n_boot: int = 4000, seed: int = 1) -> float:
    """The block-bootstrap error of one data set's ⟨s⟩ (non-null)."""
    return float(np.std(_boot_means(block_sizes(sub, block), np.random.default_rng(seed), n_boot), ddof=1))


def compare(table_a, table_b, R: float, block: int = 10, n_boot: int = 4000, seed: int = 1) -> dict:
    a, b = _sizes_at(table_a, R), _sizes_at(table_b, R)
    sa, sb = a["size"].to_numpy(), b["size"].to_numpy()
    na, nb = sa[sa > 0], sb[sb > 0]
    ma, mb = na.mean(), nb.mean()
    sea, seb = na.std(ddof=1) / math.sqrt(len(na)), nb.std(ddof=1) / math.sqrt(len(nb))
    ratio = ma / mb
    err_iid = ratio * math.hypot(sea / ma, seb / mb)
    rng = np.random.default_rng(seed)
    blocks_a, blocks_b = block_sizes(a, block), block_sizes(b, block)
    boot = _boot_means(blocks_a, rng, n_boot) / _boot_means(blocks_b, rng, n_boot)
    err_boot = float(np.std(boot, ddof=1))
    # each side's null error from its own data alone, so that a data set's null probability has one error
    # whichever data set it is set against
    null_boot = [null_error_of_blocks(bl, n_boot, seed) for bl in (blocks_a, blocks_b)]
    err = max(err_iid, err_boot)
    null_a, null_b = int((sa == 0).sum()), int((sb == 0).sum())
    fisher = stats.fisher_exact([[null_a, len(sa) - null_a], [null_b, len(sb) - null_b]])
    ad = stats.anderson_ksamp([na, nb], variant="midrank",
                              method=stats.PermutationMethod(n_resamples=999, random_state=rng))
    ks = stats.ks_2samp(na, nb)
    perm = stats.permutation_test((na, nb), lambda x, y: np.mean(x) - np.mean(y), n_resamples=9999,
                                  random_state=rng, alternative="two-sided")
    agree = abs(ratio - 1) <= 2 * err and ad.pvalue >= 0.05 and perm.pvalue >= 0.05

    pa, pb = null_probability(null_a, len(sa), null_boot[0]), null_probability(null_b, len(sb), null_boot[1])
    # the difference's error: the two sides' errors combined, and at least the two-proportion error at the
    # pooled probability (what no difference would give), since a side with no nulls has a zero error
    pooled = (null_a + null_b) / (len(sa) + len(sb))
    null_err = max(math.hypot(pa["err"], pb["err"]), math.sqrt(pooled * (1 - pooled) * (1 / len(sa) + 1 / len(sb))))

    return {
        "R": R, "n_a": len(sa), "n_b": len(sb), "n_nonnull_a": len(na), "n_nonnull_b": len(nb),
        "runs_a": int(a["seed"].nunique()), "runs_b": int(b["seed"].nunique()),
        "mean_a": ma, "sem_a": sea, "mean_b": mb, "sem_b": seb,
        "ratio": ratio, "ratio_err_iid": err_iid, "ratio_err_block_bootstrap": err_boot, "ratio_err": err,
        "ratio_sigmas": (ratio - 1) / err, "block": block,
        "null_a": pa, "null_b": pb, "null_fisher_p": float(fisher.pvalue),
        "null_diff_sigmas": (pa["p"] - pb["p"]) / null_err if null_err > 0 else 0.0,
        "anderson_darling_p": float(ad.pvalue), "ks_p": float(ks.pvalue), "permutation_mean_p": float(perm.pvalue),
        "detectable_ratio_change_80pct": Z_POWER * err,
        "agree": bool(agree),
    }


def text(res: dict, name_a: str, name_b: str) -> str:
    na, nb = res["null_a"], res["null_b"]
    return "\n".join([
        f"R = {res['R']:.2f}: {name_a} {res['n_a']} avalanches ({res['runs_a']} runs), {name_b} {res['n_b']} ({res['runs_b']} runs)",
        f"  ⟨s⟩ {name_a} {res['mean_a']:.2f} ± {res['sem_a']:.2f}, {name_b} {res['mean_b']:.2f} ± {res['sem_b']:.2f}",
        f"  ratio {res['ratio']:.3f} ± {res['ratio_err']:.3f} ({res['ratio_sigmas']:+.2f} σ; error iid {res['ratio_err_iid']:.3f}, "
        f"block bootstrap {res['ratio_err_block_bootstrap']:.3f})",
        f"  null probability {na['p']:.3f} ± {na['err']:.3f} vs {nb['p']:.3f} ± {nb['err']:.3f}, "
        f"{res['null_diff_sigmas']:+.1f} σ (errors: the larger of binomial and block bootstrap; "
        f"Fisher p = {res['null_fisher_p']:.2g}, which takes avalanches as independent)",
        f"  sizes: Anderson-Darling p = {res['anderson_darling_p']:.3f}, KS p = {res['ks_p']:.3f}, "
        f"permutation test of the means p = {res['permutation_mean_p']:.3f}",
        f"  power: a change of the ratio by {100 * res['detectable_ratio_change_80pct']:.1f} % would be detected with 80 % probability",
        f"  verdict: {'agree' if res['agree'] else 'DIFFER'}",
    ])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", help="candidate ledger folder (e.g. data/fast)")
    ap.add_argument("b", help="reference ledger folder (e.g. data/paper)")
    ap.add_argument("--R", type=float, required=True)
    ap.add_argument("--block", type=int, default=10, help="avalanches per bootstrap block (default 10)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        ta, _ = load([args.a])
        tb, _ = load([args.b])
        res = compare(ta, tb, args.R, args.block)
    except LedgerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(res, indent=2) if args.json else text(res, args.a, args.b))
    return 0


if __name__ == "__main__":
    sys.exit(main())
