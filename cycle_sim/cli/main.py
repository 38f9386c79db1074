"""``cycle-sim``: a thin command line over the cycle_sim model API.

Each sub-command lives in ``cycle_sim.cli.commands.<name>`` and defines
``register(subparsers)``, which adds its parser and sets ``func``.  Errors the
user can cause (``CycleSimError``: bad machine file, out-of-range value, a
trim that does not converge, a run that blows up) are printed on one line
on stderr, exit code 2, no traceback.
"""
import argparse
import os
import sys

from cycle_sim.cli import tools as clitools

# One BLAS thread unless the user asks otherwise (set before numpy loads): the
# algebra here is 30 x 30 matrices and small products, where OpenBLAS's
# threads only spin against the run (a 5 s ISO 8608 road: 3 ms with one
# thread, 48 ms median with two on a busy 2-core machine); the parallel
# work is the ensemble's --threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# Sub-command modules, in the order --help lists them.
COMMAND_MODULES = [
    "simulate",
    "run",
    "fmu",
    "manoeuvre",
    "ensemble",
]


def build_parser() -> argparse.ArgumentParser:
    return clitools.build_parser("cycle-sim", "Motorcycle dynamics simulator: nonlinear simulation of the machines in config/machines.", "cycle_sim.cli.commands", COMMAND_MODULES)


def main(argv=None) -> int:
    return clitools.run(build_parser(), "cycle-sim", argv)


if __name__ == "__main__":
    sys.exit(main())
