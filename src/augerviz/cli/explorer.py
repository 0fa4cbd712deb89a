"""``augerviz serve``: the browser explorer.

viser is imported inside the handler only, so the other commands start without it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from augerviz.errors import InputError

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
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
        default=Path("recordings"),
        metavar="DIR",
        help="directory listed by the Replay mode and receiving saved synthetic sessions "
        "(default: recordings)",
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
    p.set_defaults(handler=_serve)


#: Opened when ``--recording`` is not given (a bundled library file), so that a fresh
#: install + ``augerviz serve`` shows a recording with no other step.
DEFAULT_RECORDING = "devon2006_jam.h5"


def _serve(args: argparse.Namespace) -> int:
    if args.follow is not None:
        if args.recording is not None:
            raise InputError("give --follow or --recording, not both")
        args.recording = args.follow
    if args.recording is not None and not args.recording.is_file():
        raise InputError(f"recording {str(args.recording)!r}: no such file")
    if args.recording is None and (args.recordings / DEFAULT_RECORDING).is_file():
        args.recording = args.recordings / DEFAULT_RECORDING
    if not 0 <= args.port <= 65535:
        raise InputError(f"port = {args.port}: must be between 0 and 65535")
    from augerviz.explorer.app import ExplorerApp

    app = ExplorerApp(
        args.host, args.port, recording=args.recording, recordings_dir=args.recordings
    )
    app.serve_forever()  # prints the URL; returns after Ctrl-C
    return 0
