"""Names of the files a run's segment folder holds, beside LIGGGHTS' own outputs."""

TIMING = "timing.json"  # wall and CPU seconds of the segment's LIGGGHTS processes (written by decks.run)
