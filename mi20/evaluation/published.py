"""The paper's published figures (docs/design/estimator.md, section 6), to print beside ours."""

from __future__ import annotations

#: Table I: ID swaps in 50 runs, per scenario and correction mode.
SWAPS_IN_50_RUNS: dict[str, dict[str, int]] = {
    "center-5x5": {"full": 0, "no-physics": 1, "off": 8},
    "bottom-5x5": {"full": 0, "no-physics": 0, "off": 2},
    "side-7x7": {"full": 0, "no-physics": 2, "off": 14},
}

#: Tables II-IV: positional errors in cm, (mean, standard deviation), with correction on.
POSITIONAL_ERRORS_CM: dict[str, dict[str, tuple[float, float]]] = {
    "center-5x5": {"typical_mp": (0.108, 0.063), "peak_mp": (2.206, 0.449),
                   "peak_mc": (1.094, 0.426), "avg_mp": (1.311, 0.816),
                   "avg_mc": (0.723, 0.437)},
    "bottom-5x5": {"typical_mp": (0.244, 0.163), "peak_mp": (2.672, 0.467),
                   "peak_mc": (1.195, 0.504), "avg_mp": (1.025, 0.709),
                   "avg_mc": (0.571, 0.399)},
    "side-7x7": {"typical_mp": (0.223, 0.235), "peak_mp": (3.671, 1.938),
                 "peak_mc": (1.356, 1.175), "avg_mp": (1.231, 1.014),
                 "avg_mc": (0.498, 0.382)},
}

#: How many collisions the paper measured the positional errors over.
COLLISIONS: dict[str, int] = {"center-5x5": 20, "bottom-5x5": 10, "side-7x7": 20}
