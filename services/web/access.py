"""Who may steer the field view: bound beyond this PC's loopback, only a page that holds the
token (made at start with ``secrets.token_urlsafe`` and printed once in the page's URL, as
Jupyter does, or set in ``[ui] token`` or ``MI20_UI_TOKEN``); any other page sees the field,
read-only. Light to import: the system's settings check a token with it."""

from __future__ import annotations

import enum
import hmac
import ipaddress
import os
import re
import secrets
from collections.abc import Mapping
from dataclasses import dataclass

from mi20.checks import InvalidSetting

#: The environment variable that sets the token, over the system file's ``[ui] token``.
TOKEN_ENV = "MI20_UI_TOKEN"
#: The shortest token one may set (a made one is 43 characters: 32 random bytes).
MIN_TOKEN = 16
_TOKEN_CHARACTERS = re.compile(r"[A-Za-z0-9_-]+")


class Grant(enum.Enum):
    """What a page's token allows."""

    STEER = "steer"  # the right token, or none needed
    NONE = "none"  # no token given where one is needed: read-only
    WRONG = "wrong"  # a token that is not this view's


def make_token() -> str:
    """A fresh token: 32 random bytes, URL-safe base64 (43 characters)."""
    return secrets.token_urlsafe(32)


def token_problem(token: str) -> str | None:
    """What is wrong with a token one sets, or None (the token itself is never repeated)."""
    if len(token) < MIN_TOKEN:
        return (f"must be at least {MIN_TOKEN} characters (make one with: python3 -c "
                "'import secrets; print(secrets.token_urlsafe(32))')")
    if not _TOKEN_CHARACTERS.fullmatch(token):
        return "must hold only letters, digits, '-' and '_' (it goes in a URL as it is)"
    return None


def is_loopback_host(host: str) -> bool:
    """Whether a server bound to ``host`` is reachable from this PC alone: a loopback
    address or ``localhost``; any other name, 0.0.0.0 and :: are not."""
    name = host.strip("[]")
    if name in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True, slots=True)
class Access:
    """The view's token (None: anyone may steer, as on loopback with none set) and whether
    it was made at start (then the start line prints it in the page's URL)."""

    token: str | None = None
    made: bool = False

    @classmethod
    def decide(cls, host: str, token: str = "", required: bool = False) -> Access:
        """The access for a view bound to ``host``: ``token`` if set; else a token made now
        if the view is bound beyond loopback or ``required``; else open."""
        if token:
            return cls(token)
        if required or not is_loopback_host(host):
            return cls(make_token(), made=True)
        return cls()

    @classmethod
    def configured(cls, host: str, token: str = "", required: bool = False,
                   environ: Mapping[str, str] = os.environ) -> Access:
        """``decide``, ``MI20_UI_TOKEN`` (where set and not empty) taking the place of the
        file's ``token``; InvalidSetting naming the variable if it is no token."""
        return cls.decide(host, env_token(environ) or token, required)

    @property
    def open(self) -> bool:
        return self.token is None

    def check(self, given: str | None) -> Grant:
        """What ``given`` (None or '' for no token) allows, compared in constant time."""
        if self.token is None:
            return Grant.STEER
        if not given:
            return Grant.NONE
        if hmac.compare_digest(given.encode(), self.token.encode()):
            return Grant.STEER
        return Grant.WRONG

    def announced(self, url: str) -> str:
        """The page's address as the one start line gives it: with the token made at start;
        a token one set is not repeated."""
        if self.made:
            return f"{url}?token={self.token}"
        if self.token is not None:
            return f"{url} (with the token of [ui] token or {TOKEN_ENV}: {url}?token=...)"
        return url


def env_token(environ: Mapping[str, str] = os.environ) -> str:
    """The token ``MI20_UI_TOKEN`` sets ('' for none); InvalidSetting if it is no token."""
    token = environ.get(TOKEN_ENV, "")
    problem = token_problem(token) if token else None
    if problem is not None:
        raise InvalidSetting(f"{TOKEN_ENV} (environment)", problem)
    return token
