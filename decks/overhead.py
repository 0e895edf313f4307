"""Edits of the silo deck that change no physics, only what the engine spends besides it (the deck cuts).

Each cut is a switch the templates read (the global `cuts` of decks.render.environment).  decks/cuts.py
prices each one against the deck without it.  A cut in PURE_OVERHEAD gives the same events.txt as the
deck without it, for the same seed, through jams and taps (tests/test_cuts.py runs each on the tiny silo).
Only those may go into config.yaml's overhead.cuts, which the runs render.  The physics hash renders
without any cut (decks.provenance), so a kept cut leaves every data set's physics as it was.
"""

from __future__ import annotations

from settings.config import overhead_cuts

# name -> (what it changes, the engines it applies to)
CUTS = {
    "thermo_minimal": ("thermo prints the step and v_max only (the compute the checks read), not time, atoms "
                       "and ke", ("liggghts", "lammps")),
    "tap_constant": ("the walls' tap displacement is the constant 0 between taps and the sine only during one, "
                     "instead of the sine times an on/off switch at every step", ("lammps",)),
    "no_sort": ("the atoms are never sorted in memory by their position (atom_modify sort 0 0.0)",
                ("liggghts", "lammps")),
}
# the cuts that keep the events of a seed: thermo output is not read back by the integration, and the
# switched-off sine was 0 × sine, a zero (of either sign) as the constant is (no_sort reorders the sums)
PURE_OVERHEAD = frozenset({"thermo_minimal", "tap_constant"})


def check_cuts(cuts, engine: str) -> frozenset:
    """The set of cuts, each known (CUTS) and applicable to the engine, or a ValueError naming the first that is not."""
    for cut in cuts:
        if cut not in CUTS:
            raise ValueError(f"unknown deck cut {cut!r}; the cuts are {', '.join(sorted(CUTS))}")
        if engine not in CUTS[cut][1]:
            raise ValueError(f"the deck cut {cut!r} applies to {' and '.join(CUTS[cut][1])}, not to {engine}")
    return frozenset(cuts)


def kept_cuts(cfg: dict) -> tuple[str, ...]:
    """The cuts config.yaml's overhead.cuts.<engine> keeps for the config's engine, each applicable and in
    PURE_OVERHEAD, in CUTS' order, or a ValueError naming the key and the cut at fault."""
    engine, cuts = cfg.get("engine", "liggghts"), overhead_cuts(cfg)
    try:
        check_cuts(cuts, engine)
    except ValueError as exc:
        raise ValueError(f"overhead.cuts.{engine}: {exc}") from None
    for cut in cuts:
        if cut not in PURE_OVERHEAD:
            raise ValueError(f"overhead.cuts.{engine}: {cut!r} changes the events of a seed (it is not in "
                             f"PURE_OVERHEAD: {', '.join(sorted(PURE_OVERHEAD))}), so it is physics for the ledger "
                             "and cannot be hidden from the physics hash")
    return tuple(c for c in CUTS if c in cuts)  # in CUTS' order, as params.json records them
