"""The paper's two fits of ⟨s⟩(R) done our way, beside its values: one table, as rows of cells
(quantity, this fit, the paper's), that postproc.stats.fit prints as text and postproc.pages.report as Markdown.

The fits are the models' weighted least-squares fits (postproc.stats.models `wls`, ModelFit dicts, or
{"error": why}); R_c and R_0 are in units of d_ave, γ is a number.  An error is the square root of the
covariance's diagonal.
"""

from __future__ import annotations

from postproc.base.formatting import fmt

Row = tuple[str, str, str]


def power_law_rows(pl: dict, pp: dict) -> list[Row]:
    """The weighted power law ⟨s⟩ = s0 / (R_c − R)^γ beside the paper's pp (postproc.base.paper.POWER_LAW)."""
    if "params" not in pl:
        return [("power law", str(pl.get("error")), "")]
    p, e = pl["params"], pl["errors"]
    rows = [("power law R_c", fmt(p["R_c"], 4, e["R_c"]), f"{pp['R_c']} ± {pp['R_c_err']}"),
            ("power law γ", fmt(p["gamma"], 4, e["gamma"]), f"{pp['gamma']} ± {pp['gamma_err']}"),
            ("power law χ²/dof", fmt(pl["chi2_dof"], 3), f"{pp['chi2_dof']}")]
    if pl["at_bound"]:
        rows.append(("power law", "at the bound of its search (γ or R_c): these data do not constrain a divergence", ""))
    return rows


def exponential_rows(ex: dict, pe: dict) -> list[Row]:
    """The weighted exponential ⟨s⟩ = s0 10^(R/R_0_10) beside the paper's pe (postproc.base.paper.EXPONENTIAL)."""
    if "params" not in ex:
        return [("exponential", str(ex.get("error")), "")]
    p, e = ex["params"], ex["errors"]
    return [("exponential R_0, base 10: ⟨s⟩ = s0·10^(R/R_0)", fmt(p["R_0_10"], 4, e["R_0_10"]), f"{pe['R_0_10']}"),
            ("exponential R_0, natural: ⟨s⟩ = s0·e^(R/R_0)", fmt(p["R_0"], 4, e["R_0"]), fmt(pe["R_0"])),
            ("exponential χ²/dof", fmt(ex["chi2_dof"], 3), f"{pe['chi2_dof']}")]


def rows(models: dict, paper_values: dict) -> list[Row]:
    """Both fits' rows: models as fits.json holds them, paper_values its `paper` (postproc.stats.fit.PAPER)."""
    return (power_law_rows(models["power_law"]["wls"], paper_values["power_law"])
            + exponential_rows(models["exponential"]["wls"], paper_values["exponential"]))


def markdown(table: list[Row]) -> list[str]:
    """The rows as the lines of a Markdown table's body."""
    return [f"| {q} | {ours} | {theirs} |" for q, ours, theirs in table]


def text(table: list[Row], head: Row = ("fit", "this run", "paper")) -> list[str]:
    """The rows under `head` as lines of aligned text columns."""
    lines = [head, *table]
    w0, w1 = (max(len(r[i]) for r in lines) for i in (0, 1))
    return [f"{q:<{w0}}  {ours:<{w1}}  {theirs}".rstrip() for q, ours, theirs in lines]
