"""Who may drive the explorer: the websocket's Origin check and the optional access token.

Binding 127.0.0.1 keeps other machines out, but not another tab of the user's own browser:
any web page can open a websocket to ``ws://127.0.0.1:8080``. A browser always sends the
page's ``Origin`` with a websocket handshake, so the server accepts only its own origin
(``http://HOST:PORT`` of the bound host; for a loopback host also the ``localhost`` /
``127.0.0.1`` / ``[::1]`` spellings; for a wildcard bind, ``0.0.0.0``, the origin of the
``Host`` the browser asked for) plus the ones given with ``augerviz serve --allow-origin``.
A handshake without ``Origin`` is not from a browser page (a local script can do anything
the user can anyway) and is let through, subject to the token.

The token (``--token``, as Jupyter's): the URL printed is ``http://HOST:PORT/?token=…``.
viser's page connects its websocket to the page's URL *without* its query string, so the
token travels in a cookie: the page's HTTP response sets ``augerviz-token-PORT``
(``HttpOnly; SameSite=Strict``) when the page is requested with the right ``?token=``, and
the websocket handshake is accepted with that cookie or with ``?token=`` in its own URL.
Without either, the page is answered 403 with a one-line explanation and the websocket is
refused (403) before any viser message.

viser builds its ``websockets`` server internally; :func:`guarding` wraps the
``process_request`` hook viser passes to ``websockets.asyncio.server.serve`` while the
server starts, so the checks run during the HTTP handshake, ahead of viser's own file server.
"""

from __future__ import annotations

import contextlib
import hmac
import http
import ipaddress
import re
import secrets
import threading
from collections.abc import Callable, Iterable, Iterator
from http.cookies import CookieError, SimpleCookie
from typing import Any
from urllib.parse import parse_qs, urlsplit

from augerviz.errors import InputError

__all__ = ["AccessGuard", "guarding", "is_loopback", "normalise_origin", "resolve_token"]

_LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")
_WILDCARD_HOSTS = ("", "0.0.0.0", "::")
_TOKEN_RE = re.compile(r"[A-Za-z0-9._~-]{8,256}")


def is_loopback(host: str) -> bool:
    """``host`` is this machine only (``localhost``, 127.0.0.0/8, ``::1``)."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def resolve_token(spec: str, host: str) -> str | None:
    """The access token for ``--token spec``: ``auto`` (a fresh random token unless ``host``
    is a loopback address), ``none`` (no token) or the value itself."""
    if spec == "auto":
        return None if is_loopback(host) else secrets.token_urlsafe(24)
    if spec == "none":
        return None
    if not _TOKEN_RE.fullmatch(spec):
        raise InputError(
            f"--token {spec!r}: must be auto, none, or 8 to 256 characters of "
            "letters, digits and ._~-"
        )
    return spec


def normalise_origin(origin: str) -> str:
    """``scheme://host[:port]`` in lower case (an ``--allow-origin`` value, checked)."""
    text = origin.strip().rstrip("/").lower()
    parts = urlsplit(text)
    if parts.scheme not in ("http", "https") or not parts.netloc or parts.path or parts.query:
        raise InputError(
            f"--allow-origin {origin!r}: must be an origin such as http://host:8080 "
            "(scheme, host and port only)"
        )
    return text


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host.lower()


class AccessGuard:
    """The Origin and token checks of one server (see the module docstring).

    ``port`` is the port actually bound; set it once the server listens (with ``port=0``
    it is only known then). ``refused`` counts the handshakes and page requests refused.
    """

    def __init__(
        self,
        host: str,
        port: int,
        allow_origins: Iterable[str] = (),
        token: str | None = None,
    ) -> None:
        self.host = host
        self.port = port
        self.extra_origins = frozenset(normalise_origin(o) for o in allow_origins)
        self.token = token
        self.refused = 0
        self.installed = False
        self._lock = threading.Lock()

    @property
    def cookie_name(self) -> str:
        # Cookies are not scoped by port: two servers on one host need two names.
        return f"augerviz-token-{self.port}"

    def allowed_origins(self) -> frozenset[str]:
        """The origins accepted whatever the request's ``Host`` (wildcard binds also
        accept the origin of the ``Host`` asked for)."""
        names = {_url_host(self.host)} if self.host not in _WILDCARD_HOSTS else set()
        if is_loopback(self.host) or self.host in _WILDCARD_HOSTS:
            names.update(_LOOPBACK_NAMES)
        origins = {f"http://{name}:{self.port}" for name in names}
        if self.port == 80:
            origins |= {f"http://{name}" for name in names}
        return frozenset(origins) | self.extra_origins

    def origin_allowed(self, origin: str | None, host_header: str | None) -> bool:
        if origin is None:
            return True  # not a browser page
        origin = origin.strip().lower()
        if origin in self.allowed_origins():
            return True
        return (
            self.host in _WILDCARD_HOSTS
            and host_header is not None
            and origin == f"http://{host_header.strip().lower()}"
        )

    def _presented_tokens(self, request: Any) -> list[str]:
        query = parse_qs(urlsplit(request.path).query)
        found = list(query.get("token", []))
        for header in request.headers.get_all("Cookie"):
            try:
                cookie = SimpleCookie(header)
            except CookieError:
                continue
            if self.cookie_name in cookie:
                found.append(cookie[self.cookie_name].value)
        return found

    def token_ok(self, request: Any) -> bool:
        if self.token is None:
            return True
        expected = self.token.encode()
        presented = self._presented_tokens(request)
        return any(hmac.compare_digest(t.encode(), expected) for t in presented)

    def _refuse(self, connection: Any, text: str) -> Any:
        with self._lock:
            self.refused += 1
        return connection.respond(http.HTTPStatus.FORBIDDEN, text + "\n")

    def process_request(self, inner: Callable[[Any, Any], Any] | None) -> Callable[[Any, Any], Any]:
        """``inner`` (viser's page server) behind the checks, as a ``process_request``."""
        self.installed = True

        def guarded(connection: Any, request: Any) -> Any:
            upgrade = (request.headers.get("Upgrade") or "").lower() == "websocket"
            origin = request.headers.get("Origin")
            if upgrade and not self.origin_allowed(origin, request.headers.get("Host")):
                return self._refuse(
                    connection,
                    f"augerviz explorer: origin {origin} is not allowed "
                    "(augerviz serve --allow-origin adds one)",
                )
            if not self.token_ok(request):
                return self._refuse(
                    connection,
                    "augerviz explorer: open the URL printed by augerviz serve, "
                    "with its ?token=...",
                )
            response = None if inner is None else inner(connection, request)
            if response is not None and self.token is not None and not upgrade:
                response.headers["Set-Cookie"] = (
                    f"{self.cookie_name}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return guarded


_PATCH_LOCK = threading.Lock()


@contextlib.contextmanager
def guarding(guard: AccessGuard) -> Iterator[None]:
    """While a viser server starts inside this block, put ``guard`` in front of it."""
    import websockets.asyncio.server as ws_server

    original = ws_server.serve

    def serve(*args: Any, **kwargs: Any) -> Any:
        kwargs["process_request"] = guard.process_request(kwargs.get("process_request"))
        return original(*args, **kwargs)

    with _PATCH_LOCK:
        # websockets types serve as a class; the guard wraps it while the explorer runs.
        ws_server.serve = serve  # type: ignore[assignment,misc]
        try:
            yield
        finally:
            ws_server.serve = original  # type: ignore[misc]  # (as above)
