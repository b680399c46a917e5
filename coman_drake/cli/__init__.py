"""The ``coman-drake`` command line.

    coman-drake sysid --out DIR      identify stiffness and damping as in the paper's Fig. 3
    coman-drake stand --out DIR      stand with fixed references (optionally on a scenario)
    coman-drake run exp4 --out DIR   run a paper experiment in closed loop, with its baseline
    coman-drake linearize --out DIR  linearised stability of the reduced model and the full loop
    coman-drake sweep SPEC --out DIR many runs over scenario fields on Dask, rows to Parquet
    coman-drake envelope DIR         success-rate maps and largest survivable values of a sweep
    coman-drake faults --out DIR     exp4 and a walking run under each sensor fault, graded
    coman-drake walking DIR... --out OUT  walking families (and --runs): stabilised vs baseline
    coman-drake comtest run --out DIR     the Eurobench COMTEST bench on the simulated platform
    coman-drake comtest score TRIAL.csv --out DIR  score a recorded trial as the benchmark does

Run ``coman-drake COMMAND --help`` for the options of each command.
"""

import argparse
import sys

import yaml

from coman_drake.cli import comtest, many, single
from coman_drake.cli._common import _one_line


def main(argv=None) -> int:
    """Entry point of ``coman-drake``."""
    parser = argparse.ArgumentParser(
        prog="coman-drake",
        description="COMAN balance on a changing slope (Li et al., Auton. Robots 2016) in Drake.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    single.AddCommands(sub)
    many.AddCommands(sub)
    comtest.AddCommands(sub)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.func(args)
    # Configuration errors (ScenarioError is a ValueError): one line naming the argument or
    # field, exit code 2, no traceback.
    except (ValueError, yaml.YAMLError, FileNotFoundError) as e:
        print(f"coman-drake: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Ctrl-C: the runs already finished are on disk (one file each); the commands that
        # run many skip them when given the same arguments again.
        print(f"coman-drake {args.command}: interrupted; what finished is kept (the sweep, "
              "faults, walking and comtest commands resume from it when run again)",
              file=sys.stderr)
        return 130


__all__ = ["main"]
