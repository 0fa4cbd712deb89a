"""Security and resources of the explorer server (issue #13, items 1-4).

Real servers on 127.0.0.1 (no traffic leaves the machine: the unbindable host is only
bind-attempted). Clients are real websocket handshakes with chosen Origin / token, the
headless viser client of test_explorer_server for uploads, a real Chromium for the
cross-origin page, and real ``augerviz serve`` processes for bad hosts and busy ports.
"""

from __future__ import annotations

import asyncio
import http.server
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import h5py
import pytest

viser = pytest.importorskip("viser")
websockets = pytest.importorskip("websockets")

from augerviz.errors import InputError  # noqa: E402
from augerviz.explorer import upload_check  # noqa: E402
from augerviz.explorer.access import AccessGuard, normalise_origin, resolve_token  # noqa: E402
from augerviz.explorer.app import LABELS, ExplorerApp  # noqa: E402
from augerviz.explorer.replay import REPLAY_LABELS as R  # noqa: E402
from augerviz.explorer.upload_check import (  # noqa: E402
    CheckBudget,
    UploadChecker,
    check_declared_sizes,
    run_check,
)
from augerviz.explorer.uploads import MAX_UPLOAD_BYTES, UploadGuard  # noqa: E402
from helpers.browser import CHROMIUM, CHROMIUM_ARGS, need_browser, page_url  # noqa: E402
from helpers.explorer_client import WAIT_CEILING_S, HeadlessClient, wait_for  # noqa: E402
from helpers.upload_fixtures import declared_huge  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = ROOT / "recordings"
JAM = "devon2006_jam.h5"
SUBPROTOCOL = f"viser-v{viser.__version__}"


# ---------------------------------------------------------------- handshakes


def _handshake(port: int, *, origin: str | None = None, path: str = "/", **kw: Any) -> Any:
    """Open a websocket like a browser page of ``origin`` would; return the first viser
    message (bytes), or the refusal (an ``InvalidStatus``)."""

    async def go() -> Any:
        try:
            async with websockets.connect(
                f"ws://127.0.0.1:{port}{path}",
                origin=origin,
                subprotocols=[SUBPROTOCOL],
                max_size=None,
                open_timeout=10,
                **kw,
            ) as ws:
                return await asyncio.wait_for(ws.recv(), 10)
        except websockets.exceptions.InvalidStatus as exc:
            return exc

    return asyncio.run(go())


def _refused(result: Any) -> bool:
    return isinstance(result, websockets.exceptions.InvalidStatus) and (
        result.response.status_code == 403
    )


def test_foreign_origin_is_refused_and_own_origin_accepted() -> None:
    with ExplorerApp(port=0) as app:
        port = app.port
        evil = _handshake(port, origin="http://evil.example.com")
        assert _refused(evil)
        assert b"not allowed" in evil.response.body
        assert _refused(_handshake(port, origin=f"http://127.0.0.1:{port + 1}"))  # other port
        assert _refused(_handshake(port, origin="null"))  # sandboxed frame, file:// page
        assert not app.sessions and app.access.refused == 3
        for own in (f"http://127.0.0.1:{port}", f"http://localhost:{port}"):
            assert isinstance(_handshake(port, origin=own), bytes)  # viser's first message
        assert isinstance(_handshake(port), bytes)  # no Origin: not a browser page


def test_allow_origin_extends_the_accepted_origins() -> None:
    extra = "https://teach.example.org:9443"
    with ExplorerApp(port=0, access=AccessGuard("127.0.0.1", 0, [extra + "/"])) as app:
        assert isinstance(_handshake(app.port, origin=extra), bytes)
        assert isinstance(_handshake(app.port, origin=extra.upper()), bytes)
        assert _refused(_handshake(app.port, origin="http://evil.example.com"))


def test_the_token_is_needed_for_the_websocket_and_the_page() -> None:
    token = "class-2026-room-b"
    with ExplorerApp(port=0, access=AccessGuard("127.0.0.1", 0, token=token)) as app:
        port = app.port
        assert app.url == f"http://127.0.0.1:{port}/?token={token}"
        assert _refused(_handshake(port))
        assert _refused(_handshake(port, path="/?token=wrong-token"))
        assert _refused(_handshake(port, origin="http://evil.example.com", path=f"/?token={token}"))
        assert isinstance(_handshake(port, path=f"/?token={token}"), bytes)
        # The browser's way: the page sets a cookie, the websocket (no query) sends it.
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=WAIT_CEILING_S)
        assert refused.value.code == 403
        refused.value.close()  # (an open response holds the server's stop for seconds)
        with urllib.request.urlopen(app.url, timeout=WAIT_CEILING_S) as page:
            assert b"<html" in page.read().lower()
            cookie = page.headers["Set-Cookie"]
        assert cookie.startswith(f"augerviz-token-{port}={token};") and "HttpOnly" in cookie
        header = {"Cookie": cookie.split(";")[0]}
        own = f"http://127.0.0.1:{port}"
        assert isinstance(_handshake(port, origin=own, additional_headers=header), bytes)
        bad = {"Cookie": f"augerviz-token-{port}=nope-nope-nope"}
        assert _refused(_handshake(port, origin=own, additional_headers=bad))


def test_token_and_origin_options() -> None:
    assert resolve_token("auto", "127.0.0.1") is None
    assert resolve_token("auto", "localhost") is None
    assert resolve_token("auto", "::1") is None
    auto = resolve_token("auto", "0.0.0.0")
    assert auto is not None and len(auto) >= 24 and auto != resolve_token("auto", "0.0.0.0")
    assert resolve_token("none", "0.0.0.0") is None
    assert resolve_token("my-class-token", "127.0.0.1") == "my-class-token"
    for bad in ("short", "has space in it", "x" * 300):
        with pytest.raises(InputError, match="--token"):
            resolve_token(bad, "127.0.0.1")
    assert normalise_origin("HTTP://Host.Example:8080/") == "http://host.example:8080"
    for bad in ("ftp://host", "host:8080", "http://host/path"):
        with pytest.raises(InputError, match="--allow-origin"):
            normalise_origin(bad)
    guard = AccessGuard("0.0.0.0", 8080)  # wildcard: the origin of the Host asked for
    assert guard.origin_allowed("http://192.168.1.20:8080", "192.168.1.20:8080")
    assert not guard.origin_allowed("http://evil.example.com", "192.168.1.20:8080")


def _chromium() -> Any:
    need_browser()
    return pytest.importorskip("playwright.sync_api"), CHROMIUM


def test_a_real_cross_origin_page_cannot_connect_but_the_own_page_can() -> None:
    """In Chromium: a page of another origin (another local port) opens a websocket to the
    explorer and is refused; the explorer's own page, opened at its token URL, connects."""
    sync_api, chromium = _chromium()
    page_html = b"<!doctype html><html><body>other origin</body></html>"

    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.end_headers()
            self.wfile.write(page_html)

        def log_message(self, *_args: Any) -> None:
            pass

    other = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=other.serve_forever, daemon=True).start()
    token = "browser-token-123"
    app = ExplorerApp(port=0, access=AccessGuard("127.0.0.1", 0, token=token)).start()
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(chromium), args=CHROMIUM_ARGS)
            try:
                page = browser.new_page()
                page.set_default_timeout(WAIT_CEILING_S * 1000)
                page.goto(f"http://127.0.0.1:{other.server_address[1]}/")
                outcome = page.evaluate(
                    """([url, protocol]) => new Promise(done => {
                        const ws = new WebSocket(url, [protocol]);
                        ws.onopen = () => done("open");
                        ws.onclose = () => done("closed");
                    })""",
                    [f"ws://127.0.0.1:{app.port}/?token={token}", SUBPROTOCOL],
                )
                assert outcome == "closed" and not app.sessions
                page.goto(page_url(app.url))
                page.get_by_text(LABELS["depth"]).first.wait_for(timeout=120_000)
                assert len(app.wait_for_sessions(1)) == 1
            finally:
                browser.close()
    finally:
        app.stop()
        other.shutdown()


# ---------------------------------------------------------------- uploads


def test_declared_sizes_are_checked_against_what_is_stored(tmp_path: Path) -> None:
    huge = declared_huge(tmp_path / "huge.h5")
    assert huge.stat().st_size < 2_000_000
    with h5py.File(huge, "r") as f, pytest.raises(InputError, match="never written"):
        check_declared_sizes(f)
    with h5py.File(RECORDINGS / JAM, "r") as f:
        check_declared_sizes(f)  # a real recording passes
        with pytest.raises(InputError, match="an uploaded recording may hold"):
            check_declared_sizes(f, CheckBudget(declared_bytes=1000))
    reason = run_check(huge)
    assert reason is not None and reason.startswith(f"{huge}: ") and "never written" in reason
    assert run_check(RECORDINGS / JAM) is None


def _sleeping_checker(monkeypatch: pytest.MonkeyPatch, code: str = "time.sleep(120)") -> None:
    argv = [sys.executable, "-c", f"import time\n{code}"]
    monkeypatch.setattr(upload_check, "checker_argv", lambda _path, _budget: argv)


def test_the_budget_stops_a_check(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    path = tmp_path / "x.h5"
    _sleeping_checker(monkeypatch)
    assert "more than 0.5 s" in str(run_check(path, CheckBudget(wall_s=0.5)))
    burn = (
        "from augerviz.explorer.upload_check import CheckBudget, _limit_self\n"
        "_limit_self(CheckBudget(cpu_s=1))\nwhile True: pass"
    )
    _sleeping_checker(monkeypatch, burn)
    assert "more than 1 s of CPU" in str(run_check(path, CheckBudget(cpu_s=1, wall_s=60)))
    monkeypatch.setattr(upload_check, "checker_argv", lambda _p, _b: [str(path / "missing")])
    assert str(run_check(path)).startswith("cannot start the upload checker")


def test_at_most_two_checks_run_at_once(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    _sleeping_checker(monkeypatch)
    checkers = [UploadChecker() for _ in range(3)]
    done: list[str | None] = []
    threads = [c.submit(tmp_path / "x.h5", done.append) for c in checkers]
    wait_for(lambda: sum(c.process is not None for c in checkers) == 2)
    time.sleep(0.5)  # the third stays queued
    assert sum(c.process is not None for c in checkers) == 2
    for c in checkers:
        c.cancel()
    for t in threads:
        t.join(10)
    assert not done  # cancelled checks report nothing
    assert all(c.process is None or c.process.poll() is not None for c in checkers)


def _new_session(app: ExplorerApp) -> tuple[HeadlessClient, Any]:
    before = set(app.sessions)
    client = HeadlessClient(app.port)
    wait_for(lambda: set(app.sessions) - before)
    (new,) = set(app.sessions) - before
    return client, app.sessions[new]


def _depth_m(session: Any) -> float | None:
    return None if session.view is None else session.view.settings.depth_m


def _replay_client(app: ExplorerApp) -> tuple[HeadlessClient, Any]:
    client, session = _new_session(app)
    client.set_value(LABELS["mode"], "Replay")
    client.wait_for_gui(R["upload"])
    wait_for(lambda: session.driver is not None and getattr(session.driver, "guarded", None))
    return client, session


def test_a_declared_huge_upload_is_refused_and_others_are_answered(tmp_path: Path) -> None:
    huge = declared_huge(tmp_path / "huge.h5").read_bytes()
    with ExplorerApp(port=0, recordings_dir=tmp_path / "none", use_networks=False) as app:
        a, sa = _replay_client(app)
        b, sb = _new_session(app)
        try:
            a.upload(R["upload"], "huge.h5", huge)
            b.set_value(LABELS["depth"], 0.45)
            wait_for(lambda: _depth_m(sb) == 0.45)
            title, body = a.wait_for_notification("never written")
            assert title == "Not a valid recording" and body.startswith("huge.h5: /ldv/velocity")
            assert sa.driver.source is None and not sa.driver.uploads.paths
            assert sa.driver.gui["upload"].value.content == b""  # its bytes are not kept
        finally:
            a.close()
            b.close()


def test_checks_run_off_the_session_and_are_cancelled(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """While an upload's check runs (here: a checker that never ends), both this session
    and another are answered; a new upload cancels it; closing the tab cancels the next."""
    _sleeping_checker(monkeypatch)
    content = (RECORDINGS / JAM).read_bytes()
    with ExplorerApp(port=0, recordings_dir=tmp_path, use_networks=False) as app:
        a, sa = _replay_client(app)
        b, sb = _new_session(app)
        try:
            replay = sa.driver
            checker = replay.checker
            a.upload(R["upload"], "one.h5", content)
            wait_for(lambda: checker.process is not None)
            first = checker.process
            b.set_value(LABELS["depth"], 0.45)  # another session is answered
            wait_for(lambda: _depth_m(sb) == 0.45)
            a.set_value(R["speed"], 20.0)  # and so is this one
            wait_for(lambda: sa.driver.gui["speed"].value == 20.0)
            assert first.poll() is None  # still checking
            a.upload(R["upload"], "two.h5", content)
            wait_for(lambda: checker.process is not first and first.poll() is not None)
            second = checker.process
            assert second.poll() is None
        finally:
            a.close()
        wait_for(lambda: second.poll() is not None)  # the tab closed: its check is killed
        b.close()
    assert not replay.uploads.paths


def test_a_client_sending_more_than_it_announced_is_dropped(tmp_path: Path) -> None:
    with ExplorerApp(port=0, recordings_dir=tmp_path, use_networks=False) as app:
        a, session = _replay_client(app)
        guard: UploadGuard = session.driver.guarded
        uuid = a.wait_for_gui(R["upload"])
        part = b"\0" * (512 * 1024)
        a._send(
            {
                "type": "FileTransferStartUpload",
                "source_component_uuid": uuid,
                "transfer_uuid": "liar",
                "filename": "liar.h5",
                "mime_type": "",
                "part_count": 600,  # 300 MB worth of parts, for a declared 1 MB
                "size_bytes": 1_000_000,
            }
        )
        sent = 0
        try:
            for i in range(12):
                a._send(
                    {
                        "type": "FileTransferPart",
                        "source_component_uuid": uuid,
                        "transfer_uuid": "liar",
                        "part_index": i,
                        "content": part,
                    }
                )
                sent += len(part)
        except Exception:  # the server closed the connection mid-way
            pass
        wait_for(lambda: guard.dropped == 1 and session.closed)
        assert guard.buffered_bytes == 0 and not session.client.gui._current_file_upload_states
        assert guard.received_bytes <= 1_000_000 + len(part)  # it stopped taking bytes
        a.close()


class _Interface:
    def __init__(self) -> None:
        self.sent: list[Any] = []

    def queue_message(self, message: Any) -> None:
        self.sent.append(message)


class _Msg:
    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)


def test_the_limit_holds_on_bytes_received_over_all_transfers() -> None:
    states: dict[str, Any] = {}
    refused: list[tuple[str, int]] = []
    drops: list[int] = []
    guard = UploadGuard(
        _Interface(),
        states,
        "btn",
        limit=1000,
        refuse=lambda n, s: refused.append((n, s)),
        drop=lambda: drops.append(1),
    )

    def start(t: str, size: int) -> None:
        states[t] = {}  # as viser does before our handler
        guard.on_start(
            0, _Msg(source_component_uuid="btn", transfer_uuid=t, filename=t, size_bytes=size)
        )

    def part(t: str, n: int) -> None:
        guard.on_part(0, _Msg(source_component_uuid="btn", transfer_uuid=t, content=b"x" * n))

    start("big", 5000)  # announced above the limit: refused at once
    assert refused == [("big", 5000)] and "big" not in states
    start("a", 800)
    start("b", 800)
    part("a", 600)
    assert guard.buffered_bytes == 600 and not drops
    part("b", 600)  # 1200 in flight > 1000
    assert drops == [1] and "b" not in states and guard.buffered_bytes == 600
    part("a", 300)  # 900 > the 800 announced
    assert drops == [1, 1] and guard.buffered_bytes == 0 and not states
    assert MAX_UPLOAD_BYTES == 200_000_000


# ---------------------------------------------------------------- serve: host and port


_CLI = "import augerviz.cli as c; raise SystemExit(c.main())"


def _serve(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", _CLI, "serve", *args],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )


@pytest.mark.parametrize(
    ("host", "message"),
    [
        ("10.255.255.1", "cannot listen on 10.255.255.1"),  # not an address of this machine
        ("999.1.1.1", "host '999.1.1.1'"),  # not an address, not a name
    ],
)
def test_serve_with_a_bad_host_says_so_in_one_line(host: str, message: str) -> None:
    done = _serve("--host", host, "--port", "0")
    assert done.returncode == 2 and message in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_serve_on_a_busy_port_says_so_in_one_line() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        done = _serve("--host", "127.0.0.1", "--port", str(port))
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"augerviz serve: error: port {port} on 127.0.0.1 is already in use; "
        "choose another --port (--port 0: any free one)"
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--allow-origin", "evil.example.com"], "--allow-origin"),
        (["--token", "a b"], "--token"),
    ],
)
def test_serve_refuses_bad_access_options(args: list[str], message: str) -> None:
    done = _serve("--port", "0", *args)
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr


def test_serve_prints_the_token_url_and_applies_the_access_options() -> None:
    import signal

    token, extra = "my-class-token", "https://proxy.example.org"
    argv = ["serve", "--port", "0", "--token", token, "--allow-origin", extra]
    proc = subprocess.Popen(
        [sys.executable, "-c", _CLI, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        assert proc.stdout is not None
        url = ""
        end = time.monotonic() + 60.0
        while time.monotonic() < end and not url:
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith("augerviz explorer: http://"):
                url = line.split()[2]
        port = int(url.split(":")[2].split("/")[0])
        assert url == f"http://127.0.0.1:{port}/?token={token}"
        assert isinstance(_handshake(port, origin=extra, path=f"/?token={token}"), bytes)
        assert _refused(_handshake(port, origin="http://evil.example.com", path=f"/?token={token}"))
        assert _refused(_handshake(port, origin=extra))
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30.0) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


def test_an_upload_checked_in_another_mode_opens_on_return(tmp_path: Path) -> None:
    with ExplorerApp(port=0, recordings_dir=tmp_path, use_networks=False) as app:
        a, session = _replay_client(app)
        replay = session.driver
        try:
            replay.stop()  # as when the user picks another mode while the check runs
            thread = replay.upload("mine.h5", (RECORDINGS / JAM).read_bytes())
            assert thread is not None
            thread.join(60)
            assert replay.source is None and "uploaded: mine.h5" in replay.uploads.paths
            replay.start(session)  # returns at once: the opener's thread opens it
            assert replay.wait_opened()
            assert replay.label == "uploaded: mine.h5" and replay.source is not None
        finally:
            a.close()
