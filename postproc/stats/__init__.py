"""Statistics and models of the ledger's avalanches: per-R statistics, null probabilities, the models
of ⟨s⟩(R) and their fits, comparisons of data sets, the search for the paper's numbers, designs and
predictions.  Each module with a command line prints its result; none draws a page."""
