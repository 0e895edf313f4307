"""Post-processing: a run's output -> avalanches -> statistics, models, figures and pages.

Its packages are layers, and each imports only the ones below it (tests/test_layers.py):

    base      the paper's numbers, the binomial and the block bootstrap, avalanche tables read and
              written, and how numbers and results print
    frames    measurements of dumped frames: the blocking arch, the packing near the opening, a held jam
    storage   the committed ledger data/<dataset>/: harvest, check, load, move, recover
    stats     statistics and models of the ledger's avalanches, each with its command line
    pages     figures, reports and the generated pages (docs/, README.md)
"""
