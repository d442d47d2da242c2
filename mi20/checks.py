"""Value checks shared by the settings dataclasses; errors name the offending key."""

from __future__ import annotations


class InvalidSetting(ValueError):
    """A settings value out of range; ``key`` is the field's name, for the config loader."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key} {message}")
        self.key = key
        self.message = message


def require(condition: bool, key: str, message: str) -> None:
    """Raise InvalidSetting(key, message) unless condition holds."""
    if not condition:
        raise InvalidSetting(key, message)


def require_positive(settings: object, *names: str) -> None:
    """The named fields (all, if none are named) of a slotted dataclass must be positive."""
    for name in names or settings.__slots__:  # type: ignore[attr-defined]
        require(getattr(settings, name) > 0, name, "must be positive")
