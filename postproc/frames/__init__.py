"""Measurements of one dumped frame, made when a run is harvested: the blocking arch of a jam and the
packing fraction near the opening.  Above postproc.base only."""
