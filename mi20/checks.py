"""Small value checks shared by the settings dataclasses."""

from __future__ import annotations


def require_positive(settings: object) -> None:
    """Every field of a (slotted) settings dataclass must be a positive number."""
    for name in settings.__slots__:  # type: ignore[attr-defined]
        if not getattr(settings, name) > 0:
            raise ValueError(f"{name} must be positive")
