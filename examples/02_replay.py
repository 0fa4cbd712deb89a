"""Replay a recording through the monitoring pipeline in the browser (Ctrl-C stops).

Run: ``.venv/bin/python examples/02_replay.py [recordings/devon2006_jam.h5] [--port 8080]``.
The same as ``augerviz serve --recording FILE``: new browser tabs start in Replay mode with
the recording loaded. Press *Play* (speed 1×–100×, drag *Time (s)* to seek) and watch the
drawn drill follow the telemetry, the tube turn red when the jam is diagnosed, and the
*Spectrum* / *Diagnostics* tabs fill (the paper's Fig. 21, with the recording's truth).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from augerviz.explorer.app import ExplorerApp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "recording", nargs="?", type=Path, default=Path("recordings/devon2006_jam.h5")
    )
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args()
    ExplorerApp(args.host, args.port, recording=args.recording).serve_forever()


if __name__ == "__main__":
    main()
