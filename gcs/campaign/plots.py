"""A campaign's histograms (PNG): minimum clearance, energy used vs predicted, landing offset."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

HISTOGRAMS = (
    ("min_clearance_m", "minimum clearance to buildings (m)", "clearance.png"),
    ("energy_error_pct", "energy used vs predicted (%), completed missions", "energy_error.png"),
    ("landing_offset_m", "touchdown offset from the pad centre (m)", "landing_offset.png"),
)


def plot_histograms(out_dir: Path, results: Sequence[dict], title: str) -> dict[str, Path]:
    """One PNG per figure in ``out_dir``; returns {figure: path}. Flights without the figure are left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = {}
    for key, label, name in HISTOGRAMS:
        values = [r[key] for r in results if r.get(key) is not None]
        fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
        if values:
            ax.hist(values, bins=min(20, max(5, len(values) // 2)), color="#4a7bb7", edgecolor="white")
        else:
            ax.text(0.5, 0.5, "no flight has this figure", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(label)
        ax.set_ylabel("flights")
        ax.set_title(f"{title}: {len(values)} of {len(results)} flights", fontsize=10)
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path)
        plt.close(fig)
        paths[key] = path
    return paths
