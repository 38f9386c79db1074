"""Trims (steady states, thesis 7.1): the solver is ``cycle_sim.model.trim``,
in the model layer because the simulator starts runs from trims; this module
is the analysis package's name for it."""
from cycle_sim.model.trim import (DRIVE_INPUTS, JACOBIANS, Trim, default_free_inputs, solve_steady,  # noqa: F401
                                  split_drive, trim)

__all__ = ["DRIVE_INPUTS", "JACOBIANS", "Trim", "default_free_inputs", "solve_steady", "split_drive", "trim"]
