"""The exceptions of oddit: each refines the builtin it specialises."""
from __future__ import annotations

__all__ = ["OdditError", "ConfigError", "DataError", "NotFittedError",
           "TwinMismatchError", "TwinFormatError", "NotCalibratedError"]


class OdditError(Exception):
    """Base class of every error raised on purpose by oddit."""


class ConfigError(OdditError, ValueError):
    """An impossible or unknown setting (vessel, manoeuvre, parameter value)."""


class DataError(OdditError, ValueError):
    """Input data that cannot be used (missing columns, NaN, wrong units)."""


class NotFittedError(OdditError, AttributeError):
    """An estimator used before ``fit``."""


class TwinMismatchError(DataError):
    """A twin applied to data of another vessel or with other features."""


class TwinFormatError(OdditError, ValueError):
    """A twin folder that is missing, corrupted or of an unknown format version."""


class NotCalibratedError(OdditError, LookupError):
    """A twin whose calibration (decisions, recommended detector) has not been fitted yet, or lacks what is asked."""
