"""Measuring the system: the paper's evaluation and its criterion, the ball's, the published
figures, the tracking field's standard metrics (CLEAR-MOT, IDF1) and a standard tracker
beside ours (Stone Soup), the bench, the latency, re-identification and wiggle evaluations,
and the scripted demo. Each evaluation has the shape of ``Evaluation``: its jobs, a job's
run, the summary, the verdict.
"""

from mi20.exports import lazy_exports

__all__ = [
    "ALL_VARIANTS",
    "AutoReidEvaluation",
    "BallEvaluation",
    "Breach",
    "DemoRun",
    "Evaluation",
    "LatencyEvaluation",
    "PaperEvaluation",
    "Row",
    "RunResult",
    "SwapCounter",
    "Together",
    "Variant",
    "Verdict",
    "WiggleEvaluation",
    "evaluate",
    "head_on",
    "judge",
    "observe",
    "run_all",
    "run_head_on",
    "run_job",
    "summarise",
    "swapped_ids",
    "time_estimator",
    "variant_config",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Evaluation": "base",
    "Verdict": "base",
    "run_all": "base",
    "Together": "base",
    "BallEvaluation": "ball",
    "PaperEvaluation": "paper",
    "LatencyEvaluation": "latency",
    "AutoReidEvaluation": "autoreid",
    "WiggleEvaluation": "wiggle",
    "Variant": "paper",
    "RunResult": "paper",
    "Row": "paper",
    "ALL_VARIANTS": "paper",
    "evaluate": "paper",
    "run_job": "paper",
    "summarise": "paper",
    "variant_config": "paper",
    "Breach": "criterion",
    "judge": "criterion",
    "SwapCounter": "swaps",
    "swapped_ids": "swaps",
    "time_estimator": "bench",
    "DemoRun": "demo",
    "run_head_on": "demo",
    "head_on": "scripted",
    "observe": "scripted",
})
