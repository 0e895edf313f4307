"""The picture of a jam draws the blocking arch that postproc.frames.arches finds: its disks outlined, the chain
of their centres and its largest angle, on the real jams of tests/data/tiny_run."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from postproc.pages import figures as F  # noqa: E402
from postproc.frames.arches import Silo, find_arch, frame_arrays, load_params  # noqa: E402
from runfiles.parsers import iter_dump_frames  # noqa: E402

from conftest import TINY_RUN  # noqa: E402


def test_the_arch_drawn_is_the_arch_found_with_its_largest_angle_marked(tmp_path):
    params = load_params(TINY_RUN)
    drawn = 0
    for k, frame in enumerate(iter_dump_frames(TINY_RUN / "jams.dump")):
        xy, radius, _, ids = frame_arrays(frame, TINY_RUN / "jams.dump", k)
        found = find_arch(xy, radius, ids, Silo.from_params(params))
        fig, ax = plt.subplots()
        F.plot_jammed(ax, frame, params)
        red = [p for p in ax.patches if p.get_edgecolor()[:3] == (1.0, 0.0, 0.0)]
        assert len(red) == found.n_disks, k
        centres = {tuple(np.round(p.center, 9)) for p in red}
        where = {int(i): j for j, i in enumerate(np.asarray(ids))}
        assert centres == {tuple(np.round(xy[where[i]], 9)) for i in found.ids}
        marks = [t.get_text() for t in ax.texts]
        if found.max_angle is not None:
            assert marks == [f"{found.max_angle:.0f}°"]
            assert f"arch of {found.n_disks} disks, largest angle {found.max_angle:.0f}°" in ax.get_title()
            drawn += 1
        else:
            assert marks == []
        plt.close(fig)
    assert drawn >= 1  # the fixture's jams hold at least one arch of three disks or more
    out = F.make_jammed(TINY_RUN, tmp_path / "jammed.png")
    assert out.stat().st_size > 10_000
