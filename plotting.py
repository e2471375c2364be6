"""The few lines every PNG plot of roadsim shares: the non-interactive backend, and
finishing a figure (grid, legend, layout, save at 120 dpi, close)."""

from __future__ import annotations

import pathlib


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path, axes=(), legend: bool = True) -> None:
    """Grids (and legends) ``axes``, lays ``fig`` out, writes it to ``path`` and closes it."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        if legend and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
