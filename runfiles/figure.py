"""A matplotlib figure saved whole or not at all (runfiles.atomic), then closed."""

from __future__ import annotations

from pathlib import Path

from .atomic import replace_with


def save_figure(fig, path, dpi: int = 120, **savefig) -> Path:
    """Lay `fig` out, write it to `path` through a temporary file and a rename, and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    try:
        replace_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, **savefig))
    finally:
        plt.close(fig)
    return Path(path)
