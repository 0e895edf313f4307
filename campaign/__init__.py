"""The campaign: independent runs that accumulate avalanches in the committed ledger (data/)."""
