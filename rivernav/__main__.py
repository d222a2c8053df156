"""`python -m rivernav <command>`: the notebooks' jobs from the command line.

    python -m rivernav train --profile paper        # what `make train` runs: the shipped DQN checkpoint
    python -m rivernav train --profile quick        # the same pipeline in about a minute, into build/
    python -m rivernav plan --map achao --upstream  # an energy-optimal route with MEO-BIT*
    python -m rivernav navigate --episodes 20       # the hybrid on held-out episodes among traffic
    python -m rivernav reproduce --profile paper    # what `make reproduce` runs: every notebook, the report

Each command is one subparser with its own `run(args)`; add new ones in `COMMANDS`.
"""

from __future__ import annotations

import argparse
import sys

from rivernav.commands import add_navigate, add_plan, add_reproduce
from rivernav.errors import RivernavError


def add_train(sub) -> None:
    from rivernav.dqn.profiles import PROFILES

    p = sub.add_parser("train", help="train the DQN and ship its checkpoint", description=run_train.__doc__)
    p.add_argument("--profile", choices=sorted(PROFILES), default="quick", help="training profile (default: quick)")
    p.add_argument("--out", default=None, help="shipped agent file (default: the profile's, e.g. data/checkpoints/)")
    p.add_argument("--resume", action="store_true", help="continue the run from build/checkpoints/<name>.full.pt")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run_train)


def run_train(args) -> int:
    """Train a DQN profile, ship the best validated weights and evaluate them on 100 held-out seeds."""
    from rivernav.dqn.profiles import run_profile

    try:
        run_profile(args.profile, args.out, resume=args.resume, overwrite=args.overwrite,
                    progress=not args.no_progress)
    except KeyboardInterrupt as stop:
        print(f"\ninterrupted: {stop}; continue with `python -m rivernav train --profile {args.profile} --resume`"
              f"{' --overwrite' if args.overwrite else ''}", file=sys.stderr)
        return 130
    return 0


COMMANDS = [add_train, add_plan, add_navigate, add_reproduce]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rivernav", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="command")
    for add in COMMANDS:
        add(sub)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except RivernavError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
