"""The Training mode's hidden scenarios without a browser: what an operator sees, the
pipeline's verdict and what gave each case away.

Run: ``.venv/bin/python examples/03_training.py [--cases 3] [--seed 1]``. Each case is
40 s of synthetic drilling (20 s nominal, then the hidden condition) run through the whole
monitoring pipeline; in the explorer (``augerviz serve``, mode *Training*) you answer before
the truth is revealed.
"""

from __future__ import annotations

import argparse

import numpy as np

from augerviz.diagnostics.networks import load_networks
from augerviz.errors import InputError
from augerviz.explorer.quiz import draw_case, explain, run_case
from augerviz.explorer.quiz_cases import telemetry_table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    try:
        networks = load_networks()
    except InputError as exc:
        print(f"(running without networks: {exc})")
        networks = None
    rng = np.random.default_rng(args.seed)
    for number in range(1, args.cases + 1):
        case = draw_case(rng, number)
        run = run_case(case, networks)
        fused = run.verdict()
        print(f"\n## Scenario {number}: {case.length_m:.2f} m auger\n")
        print(telemetry_table(run))
        if fused is not None:
            p = fused.probabilities[fused.condition]
            print(f"\npipeline: {fused.condition} (fused p = {p:.2f})")
        print(f"truth: {case.condition} (severity {case.severity:.2f})")
        print(f"giveaway — {explain(run)}")


if __name__ == "__main__":
    main()
