"""Contact physics of one frame: first contact (SAT), impulse, broad phase, contact islands,
the event-ordered reference solver, static separation, the paper's literal octagon, and the
ball against the robots' boxes (``ball_contact``).
"""

from mi20.exports import lazy_exports

__all__ = [
    "CollisionConfig",
    "CollisionMode",
    "Contact",
    "ContactEvent",
    "ContactSolver",
    "CorrectedBody",
    "Correction",
    "CrossingPaths",
    "FrameBodies",
    "FrameCorrection",
    "MovingBody",
    "Penetration",
    "RigidBody",
    "Solver",
    "WallBodies",
    "collide",
    "contact_solver",
    "correct",
    "correct_frame",
    "fixed_body",
    "octagon",
    "overlap_interval",
    "penetration",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "CollisionMode": "correction",
    "Solver": "correction",
    "CollisionConfig": "correction",
    "MovingBody": "correction",
    "ContactEvent": "correction",
    "CorrectedBody": "correction",
    "Correction": "correction",
    "FrameBodies": "correction",
    "FrameCorrection": "correction",
    "WallBodies": "correction",
    "correct_frame": "correction",
    "correct": "correction",
    "ContactSolver": "correction",
    "contact_solver": "correction",
    "Penetration": "sat",
    "penetration": "sat",
    "Contact": "first_contact",
    "overlap_interval": "first_contact",
    "RigidBody": "impulse",
    "fixed_body": "impulse",
    "collide": "impulse",
    "octagon": "critical_area",
    "CrossingPaths": "critical_area",
})
