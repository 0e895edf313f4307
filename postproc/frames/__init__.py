"""Measurements of dumped frames: the blocking arch of a jam and the packing fraction near the opening,
made when a run is harvested, and a jam held without a tap (held: it runs LIGGGHTS on one jam and
judges the frames).  Above postproc.base only."""
