"""The study's reference-route data the benchmarks compare with: legs, best paths known, Fig. 4 runs."""

from __future__ import annotations

import csv
from pathlib import Path

STUDY_RESULTS_CSV = Path(__file__).resolve().parent / "study_results.csv"
LEGS = ("S->G1", "G1->G2", "G2->G3", "G3->G4", "G4->G5")
BEST_KNOWN_M = {"S->G1": 422.8, "G1->G2": 310.4, "G2->G3": 1495.5, "G3->G4": 2658.1, "G4->G5": 2056.5}
"""Best paths known, buildings solid to the ground, no margin (the study's city data README)."""
STUDY_SAMPLERS = ("funnel", "uniform")


def load_study_results(path: Path = STUDY_RESULTS_CSV) -> dict[str, dict[str, list[dict]]]:
    """{sampler: {leg: [ {planning_time_s, tree_nodes, iterations}, ... one per run ]}}."""
    out: dict[str, dict[str, list[dict]]] = {s: {leg: [] for leg in LEGS} for s in STUDY_SAMPLERS}
    with path.open(encoding="utf-8") as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        for r in rows:
            out[r["sampler"]][r["leg"]].append(
                {
                    "planning_time_s": float(r["planning_time_s"]),
                    "tree_nodes": int(r["tree_nodes"]),
                    "iterations": int(r["iterations"]),
                }
            )
    return out
