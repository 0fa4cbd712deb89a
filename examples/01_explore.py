"""Start the explorer and open the printed URL in a browser (Ctrl-C stops).

Run: ``.venv/bin/python examples/01_explore.py [--port 8080]``. The same as
``augerviz serve``. Every browser tab gets its own controls: move the drill depth, impose a
jam and watch f1, f2, f3, the mode shapes and the fault colours change.
"""

from __future__ import annotations

import argparse

from augerviz.explorer.app import ExplorerApp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args()
    ExplorerApp(args.host, args.port).serve_forever()


if __name__ == "__main__":
    main()
