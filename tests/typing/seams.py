"""The estimator's seams, for the type checker: each implementation satisfies its protocol.

Not a test module: ``tests/core/estimator/test_seams.py`` runs mypy on this file (and on a
copy with a method missing, which must fail).
"""

from __future__ import annotations

from mi20.estimator.banks import BatchedBank, FilterBank, FilterpyBank, Shape, make_bank
from mi20.estimator.filters import Backend, BallNoise, RobotNoise
from mi20.estimator.gating import Gating, GatingConfig, GlobalGating, NearestGating, gating_for

robots = Shape.robot(RobotNoise())
batched: FilterBank = BatchedBank(robots)
reference: FilterBank = FilterpyBank(robots)
ball: FilterBank = BatchedBank(Shape.ball(BallNoise()))
picked: FilterBank = make_bank(Backend.FILTERPY, robots)

nearest: Gating = NearestGating()
global_: Gating = GlobalGating(GatingConfig())
chosen: Gating = gating_for(GatingConfig())
