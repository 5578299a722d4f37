"""inferctl: identification for robust inferential control.

Implements the method of Grassens (2010), "System identification for robust
inferential control applied to a prototype motion system" (TU/e), on a digital
twin of its flexible-beam setup.  Frequencies are in Hz at every user-facing
surface and in rad/s inside the library; every name says which.
"""

from inferctl.errors import (
    AssumptionError,
    ConvergenceError,
    DataError,
    InferctlError,
    ShapeError,
)

__all__ = [
    "AssumptionError",
    "ConvergenceError",
    "DataError",
    "InferctlError",
    "ShapeError",
]
__version__ = "0.1.0"
