"""Profile plots of 1D runs against their reference solution (matplotlib, Agg backend)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from tisph.output.atomic import atomic_path


def plot_profiles(path: Path, runs: list, reference, title: str) -> Path:
    """rho, P, v, u (and q where a run has it) against x, one line per run, reference dashed.

    ``runs``: list of (label, x, fields dict); ``reference``: (x, fields dict) or None.
    """
    # imported here, and without pyplot (its start-up alone is half a second): runs without
    # plots do not pay for matplotlib at all
    from matplotlib.figure import Figure

    names = ["rho", "P", "v", "u"]
    if any("q" in fields for _, _, fields in runs):
        names.append("q")
    fig = Figure(figsize=(7, 2.0 * len(names)))
    axes = fig.subplots(len(names), 1, sharex=True)
    for ax, name in zip(axes, names):
        if reference is not None and name in reference[1]:
            ax.plot(reference[0], reference[1][name], "k--", lw=1.0, label="exact")
        for k, (label, x, fields) in enumerate(runs):
            if name in fields:  # one colour per run in every panel, also where a run lacks a field
                order = np.argsort(x)
                ax.plot(x[order], fields[name][order], ".", ms=2.0, label=label, color=f"C{k}")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("x")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
