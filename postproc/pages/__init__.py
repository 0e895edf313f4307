"""The top layer of postproc: the figures, the reports, the verdict past the paper's range, and the
generated results pages: docs/results.md, an index that answers first, and one page per question
under docs/results/, each written from the committed ledger alone (`python -m postproc.pages`).

PAGES names every page the generator writes, in the index's order, with the question it answers; the docs
rule declares each as an output, and tests/test_prose.py measures each.
"""

from __future__ import annotations

INDEX = "results.md"  # under docs/
PAGES = (  # (file under docs/, title, the question it answers)
    ("results/reproduction.md", "The reproduction", "The paper's four figures for both physics, and the fits of ⟨s⟩(R)."),
    ("results/search.md", "The search for the paper's numbers", "Each point's targets, the κ scan and the second knobs."),
    ("results/validation.md", "The validation of the time step", "`fast14` against `paper` at the R both hold."),
    ("results/arches.md", "The arches", "The blocking arch of each jam, and how often a tap fails to break it."),
    ("results/flow.md", "The flow rate", "The discharge rate during flow, fitted by the 2-D Beverloo law."),
    ("results/engines.md", "The engines and their costs", "The same physics in LAMMPS and in LIGGGHTS, and what each costs."),
    ("results/variants.md", "The variants", "What each modelling choice does to the avalanches."),
    ("results/ledger.md", "The ledger", "The avalanches, runs and core-hours of each data set."),
)
MAX_INDEX_LINES = 80
MAX_PAGE_LINES = 250


def files() -> list[str]:
    """Every generated page, relative to docs/: the index first."""
    return [INDEX, *(name for name, _, _ in PAGES)]
