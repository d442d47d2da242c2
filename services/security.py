"""CURVE security for links across a LAN: ZeroMQ's own encryption and authentication
(``zmq.auth``), with one key pair per module made by ``mi20 keys``.

The module that binds a link is its CURVE server; whoever connects must know that module's
public key and hold a key pair whose public half is in the keys folder, or ZeroMQ refuses
it. Links inside one process (``inproc://``) need no keys.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.asyncio import AsyncioAuthenticator

#: Whoever holds a key pair: the five modules, and the observers (``mi20 launch``'s and
#: ``mi20 status``'s watch of the world and truth links).
OBSERVER = "observer"
KEY_OWNERS = ("sim", "vision", "estimator", "decision", "rf", OBSERVER)
#: The module that binds each link (``[links]`` key): its public key is the link's server key.
BINDERS = {"camera": "vision", "vision": "vision", "world": "estimator",
           "wheels": "decision", "truth": "sim", "control": "estimator"}


def create_keys(folder: Path) -> list[Path]:
    """A key pair per owner in ``folder`` (``NAME.key`` public, ``NAME.key_secret`` readable
    by its owner only); the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in KEY_OWNERS:
        public, secret = zmq.auth.create_certificates(folder, name)
        os.chmod(secret, 0o600)
        written += [Path(public), Path(secret)]
    return written


def missing_keys(folder: Path) -> list[str]:
    """The key files a system needs that ``folder`` lacks: every owner's public key, and a
    secret key (a container holds its own only: docker/compose.yaml; ``Keyring.load`` says
    when the one a process needs is not there)."""
    missing = [f"{name}.key" for name in KEY_OWNERS if not (folder / f"{name}.key").is_file()]
    if not any((folder / f"{name}.key_secret").is_file() for name in KEY_OWNERS):
        missing.append("a NAME.key_secret")
    return missing


@dataclass(frozen=True, slots=True)
class Keyring:
    """One process's keys: its own pair, and the server key of every link by URL."""

    public: bytes
    secret: bytes
    servers: dict[str, bytes]  # link URL -> the public key of the module that binds it
    folder: Path

    @classmethod
    def load(cls, folder: Path, identity: str, links: dict[str, str]) -> Keyring:
        """``identity``'s keys, and the server keys of ``links`` (``[links]`` key -> URL);
        FileNotFoundError naming the file if ``identity``'s secret key is not there."""
        mine = folder / f"{identity}.key_secret"
        if not mine.is_file():
            raise FileNotFoundError(f"{mine} is missing: {identity} needs its own secret key "
                                    "(made by 'mi20 keys')")
        public, secret = zmq.auth.load_certificate(mine)
        servers = {url: zmq.auth.load_certificate(folder / f"{BINDERS[name]}.key")[0]
                   for name, url in links.items() if url.startswith("tcp://")}
        return cls(public, secret, servers, folder)

    def apply(self, socket: zmq.Socket, url: str, bind: bool) -> None:
        """Make ``socket`` a CURVE server (binding) or a client of the link's server."""
        if not url.startswith("tcp://"):
            return
        socket.curve_publickey = self.public
        socket.curve_secretkey = self.secret
        if bind:
            socket.curve_server = True
        else:
            try:
                socket.curve_serverkey = self.servers[url]
            except KeyError:
                raise ValueError(f"no server key for {url}: it is not one of the system's "
                                 "links") from None


def readdress(context: zmq.Context, keys: str, identity: str, links: dict[str, str]) -> None:
    """Learn the links' server keys again, at the addresses the peers really bound (a
    link bound to port 0 is found at its real port)."""
    from mi20.services.links import secure  # (links imports this module)

    secure(context, Keyring.load(Path(keys), identity,
                                 {key: url for key, url in links.items() if key in BINDERS}))


def start_authenticator(context: zmq.Context, folder: Path) -> AsyncioAuthenticator:
    """ZeroMQ's authenticator for ``context``: a connection is let in only if its public
    key is in ``folder``. Stop it when done."""
    authenticator = AsyncioAuthenticator(context)
    authenticator.start()
    authenticator.configure_curve(domain="*", location=str(folder))
    return authenticator


def is_loopback(url: str) -> bool:
    """Whether a link stays on this host: ``inproc://``, ``ipc://``, or TCP on a loopback
    address."""
    if not url.startswith("tcp://"):
        return True
    host = url.removeprefix("tcp://").rpartition(":")[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def secure_links(context: zmq.Context, keys: str, identity: str,
                 links: dict[str, str]) -> AsyncioAuthenticator | None:
    """With a keys folder, make every tcp:// link of ``context`` CURVE-secured as
    ``identity`` and start the authenticator (returned, to stop at the end); without, None."""
    if not keys:
        return None
    from mi20.services.links import secure  # (links imports this module)

    folder = Path(keys)
    secure(context, Keyring.load(folder, identity, links))
    return start_authenticator(context, folder)
