"""The committed ledger data/<dataset>/ and the sweep's combined tables: harvest, check, load, move and
recover.  It measures frames (postproc.frames) as it harvests; `campaign` writes through it."""
