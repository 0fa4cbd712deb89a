"""``augerviz serve``: the browser explorer.

viser is imported inside the handler only, so the other commands start without it.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from augerviz.errors import InputError

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "serve",
        help="start the browser 3D explorer (tube, modes, live pipeline, replay, training)",
        description="Serve the explorer: open the printed URL in a browser. Every browser tab "
        "is its own session with four modes: Explore (models), Synthetic (a live stream from "
        "the sliders through the monitoring pipeline), Replay (a recording) and Training "
        "(diagnose a hidden scenario). Ctrl-C stops the server.",
    )
    p.add_argument(
        "--recording",
        type=Path,
        help="recording to replay: preselected in the Replay mode, which new tabs then start "
        f"in (default: {DEFAULT_RECORDING} from the recordings directory)",
    )
    p.add_argument(
        "--recordings",
        type=Path,
        default=None,
        metavar="DIR",
        help="directory listed by the Replay mode and receiving saved synthetic sessions "
        "(default: the bundled library, or $AUGERVIZ_RECORDINGS; sessions then go to "
        "$AUGERVIZ_SESSIONS or ~/.local/share/augerviz/sessions)",
    )
    p.add_argument(
        "--scores",
        type=Path,
        metavar="FILE",
        help="append one JSON line per answered Training case (time, session, name, case, "
        "guess, truth, correct, running score) to FILE, e.g. scores.jsonl",
    )
    p.add_argument(
        "--follow",
        type=Path,
        metavar="LIVE.h5",
        help="a growing recording to watch live (Replay pinned to its newest data); "
        "the same as --recording for a finished file",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; 0 = any free)")
    p.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="also accept browser pages from ORIGIN (e.g. https://proxy.example.org); "
        "repeatable (default: only the server's own http://HOST:PORT)",
    )
    p.add_argument(
        "--token",
        default="auto",
        metavar="auto|none|VALUE",
        help="access token, printed in the URL (?token=...) and required to connect; "
        "auto (default): a random one unless --host is a loopback address",
    )
    p.set_defaults(handler=_serve)

    q = sub.add_parser(
        "scores",
        help="summarise a Training scores log (augerviz serve --scores): one row per trainee",
        description="Read the JSON lines `augerviz serve --scores FILE` appended and print each "
        "session's trainee, answers and correct answers (the latest running score).",
    )
    q.add_argument("log", type=Path, help="the scores log, e.g. scores.jsonl")
    q.set_defaults(handler=_scores)


#: Opened when ``--recording`` is not given (a bundled library file), so that a fresh
#: install + ``augerviz serve`` shows a recording with no other step.
DEFAULT_RECORDING = "devon2006_jam.h5"


def _serve(args: argparse.Namespace) -> int:
    if args.follow is not None:
        if args.recording is not None:
            raise InputError("give --follow or --recording, not both")
        args.recording = args.follow
    follow = args.follow is not None
    if args.recording is not None and not follow and not args.recording.is_file():
        raise InputError(f"recording {str(args.recording)!r}: no such file")
    if follow and args.recording.exists() and not args.recording.is_file():
        raise InputError(f"recording {str(args.recording)!r}: not a regular file")
    from augerviz.recording.library import default_recordings_dir

    library = default_recordings_dir() if args.recordings is None else args.recordings
    if args.recording is None and (library / DEFAULT_RECORDING).is_file():
        args.recording = library / DEFAULT_RECORDING
    if not 0 <= args.port <= 65535:
        raise InputError(f"port = {args.port}: must be between 0 and 65535")
    from augerviz.explorer.access import AccessGuard, resolve_token
    from augerviz.explorer.binding import check_bindable

    # Host, port and access options are checked before the explorer's imports (viser, the
    # pipeline: seconds of start-up): a mistyped option is told at once. (The app checks the
    # address again when it binds.)
    check_bindable(args.host, args.port)
    token = resolve_token(args.token, args.host)
    access = AccessGuard(args.host, args.port, args.allow_origin, token)
    from augerviz.explorer.app import ExplorerApp

    app = ExplorerApp(
        args.host,
        args.port,
        recording=args.recording,
        recordings_dir=args.recordings,
        access=access,
        scores=args.scores,
        follow=follow,
    )
    app.serve_forever()  # prints the URL; returns after Ctrl-C (raises InputError: bad host)
    left = app.wait_threads()
    if left:  # stuck past every bounded wait: exiting now beats hanging in h5py's finaliser
        print(f"augerviz explorer: not waiting for {', '.join(left)}", flush=True)
        sys.stderr.flush()
        os._exit(0)
    return 0


def _scores(args: argparse.Namespace) -> int:
    from augerviz.explorer.scores import read_scores, summarise_scores

    rows = summarise_scores(read_scores(args.log))
    print(f"{'session':>7s}  {'name':20s}  {'answered':>8s}  {'correct':>7s}  {'%':>5s}")
    for r in rows:
        print(
            f"{r.session:7d}  {r.name or '-':20s}  {r.answered:8d}  {r.correct:7d}  "
            f"{r.percent:5.0f}"
        )
    print(f"{len(rows)} trainee(s), {sum(r.answered for r in rows)} answer(s)")
    return 0
