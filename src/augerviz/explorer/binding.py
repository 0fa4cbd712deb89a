"""Where the explorer listens: check ``--host`` / ``--port`` before viser tries them.

viser retries the next port on any ``OSError`` (a thousand times), so a host that cannot be
bound hangs, an unresolvable one prints a thread traceback and hangs, and a busy port is
silently replaced by the next one. :func:`check_bindable` resolves the host (with a timeout)
and binds a socket to every address it resolves to, as asyncio will, then closes them: a
bind sends no traffic. A problem is one :class:`~augerviz.errors.InputError` line; a busy
port is refused too (the URL handed out stays the one asked for).
"""

from __future__ import annotations

import errno
import socket
import threading
from typing import Any

from augerviz.errors import InputError

__all__ = ["RESOLVE_TIMEOUT_S", "check_bindable", "resolve_host"]

#: Longest wait for the host name to resolve (a dead DNS server would otherwise hang ``serve``).
RESOLVE_TIMEOUT_S = 5.0

_AddrInfo = tuple[Any, ...]


def resolve_host(host: str, port: int, timeout_s: float = RESOLVE_TIMEOUT_S) -> list[_AddrInfo]:
    """The addresses ``host`` listens on (``getaddrinfo`` as asyncio's ``create_server``)."""
    result: list[Any] = []

    def lookup() -> None:
        try:
            result.append(
                socket.getaddrinfo(
                    host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
                )
            )
        except (OSError, UnicodeError) as exc:
            result.append(exc)

    worker = threading.Thread(target=lookup, name="augerviz-resolve", daemon=True)
    worker.start()
    worker.join(timeout_s)
    if not result:
        raise InputError(f"host {host!r}: not resolved within {timeout_s:g} s")
    found = result[0]
    if isinstance(found, BaseException):
        reason = getattr(found, "strerror", None) or str(found) or type(found).__name__
        raise InputError(f"host {host!r}: not an address of this machine or a name ({reason})")
    return list(dict.fromkeys(found))


def check_bindable(host: str, port: int, timeout_s: float = RESOLVE_TIMEOUT_S) -> None:
    """Raise :class:`InputError` (one line) unless ``host:port`` can be listened on."""
    for family, kind, proto, _name, address in resolve_host(host, port, timeout_s):
        sock = socket.socket(family, kind, proto)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio does
            if family == socket.AF_INET6 and hasattr(socket, "IPPROTO_IPV6"):
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            sock.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise InputError(
                    f"port {port} on {host} is already in use; choose another --port "
                    "(--port 0: any free one)"
                ) from None
            raise InputError(
                f"host {host!r}: cannot listen on {address[0]} ({exc.strerror or exc}); "
                "use an address of this machine, e.g. 127.0.0.1, or 0.0.0.0 for all"
            ) from None
        finally:
            sock.close()
