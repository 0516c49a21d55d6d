"""Matplotlib for the CLI's plots: headless, and saved whole or not at all."""

from __future__ import annotations

from engine.ecs.atomic import atomic_path


def pyplot():
    import matplotlib

    matplotlib.use("Agg")  # no display needed
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: str) -> None:
    plt = pyplot()
    try:
        with atomic_path(out) as tmp:
            fig.savefig(tmp, dpi=100)
    finally:
        plt.close(fig)
