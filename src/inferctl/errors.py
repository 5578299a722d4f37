"""Exception types of inferctl.

Every error raised on bad input derives from :class:`InferctlError` and from the
matching built-in (``ValueError`` or ``RuntimeError``), so callers can catch either.
Messages say what is wrong, with shapes and values, and what to do about it.
"""

__all__ = ["AssumptionError", "ConvergenceError", "DataError", "InferctlError", "ShapeError"]


class InferctlError(Exception):
    """Base class of all inferctl errors."""


class ShapeError(InferctlError, ValueError):
    """An array or system has the wrong shape or dimension; the message prints the shapes."""


class DataError(InferctlError, ValueError):
    """Data are unusable: NaN/inf, unequal lengths, non-periodic, off-grid, non-integer periods."""


class AssumptionError(InferctlError, ValueError):
    """A synthesis or factorization assumption is violated; the message names the condition.

    Attributes
    ----------
    condition : str
        Short name of the violated condition, e.g. ``"stabilizable"``,
        ``"detectable"``, ``"rank D12"``, ``"rank D21"``, ``"imaginary-axis zeros P12"``,
        ``"stable weight"``, ``"proper weight"``.
    """

    def __init__(self, condition: str, message: str) -> None:
        super().__init__(f"[{condition}] {message}")
        self.condition = condition


class ConvergenceError(InferctlError, RuntimeError):
    """A bounded iteration did not reach its tolerance; the message says what was tried."""
