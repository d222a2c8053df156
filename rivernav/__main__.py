"""`python -m rivernav <command>`: the notebooks' jobs from the command line.

    python -m rivernav train --profile paper --out build/train/dqn_achao.pt  # `make train`: Table 1
    python -m rivernav train --profile quick        # the same pipeline in about a minute, into build/
    python -m rivernav plan --map achao --upstream  # an energy-optimal route with MEO-BIT*
    python -m rivernav navigate --episodes 20       # the hybrid on held-out episodes among traffic
    python -m rivernav reproduce --profile paper    # what `make reproduce` runs: every notebook, the report
    python -m rivernav book --profile paper         # `make book`: the course book from the executed notebooks

Each command is one subparser with its own `run(args)`; add new ones in `COMMANDS`.
"""

from __future__ import annotations

import argparse
import errno
import sys

from rivernav.book import add_book
from rivernav.commands import add_navigate, add_plan, add_reproduce, add_train
from rivernav.errors import RivernavError
from rivernav.study.sweep_command import add_sweep

COMMANDS = [add_train, add_plan, add_navigate, add_reproduce, add_book, add_sweep]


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
    except KeyboardInterrupt:  # the commands that can resume catch it themselves and say how
        print(f"\ninterrupted; nothing half-written was kept; run the same `python -m rivernav {args.command}` "
              "command again (a sweep resumes from its finished cells)", file=sys.stderr)
        return 130
    except OSError as err:  # a file or folder the command could not read or write, a full disk, ...
        print(f"error: {os_message(err)}", file=sys.stderr)
        return 2
    except ValueError as err:  # a value rivernav did not check itself: still one line, with what to report
        print(f"error: {type(err).__name__}: {one_line(err)} (an input rivernav should have checked; please "
              "report it with the command)", file=sys.stderr)
        return 2


def one_line(err: BaseException) -> str:
    return " ".join(str(err).split())


def os_message(err: OSError) -> str:
    """An OSError as one line naming the file and the fix, e.g. a read-only folder or a full disk."""
    where = f" {err.filename}" if err.filename else ""
    fix = {errno.EACCES: "choose a folder you can write to, or fix its permissions",
           errno.EPERM: "choose a folder you can write to, or fix its permissions",
           errno.ENOSPC: "free some disk space", errno.EROFS: "choose a folder on a writable disk",
           errno.ENOENT: "check the path", errno.EISDIR: "give a file name, not a folder",
           errno.ENOTDIR: "a part of the path is a file, not a folder"}.get(err.errno, "check the path and try again")
    return f"cannot use{where}: {err.strerror or one_line(err)}; {fix}"


if __name__ == "__main__":
    sys.exit(main())
