"""ccik's exceptions: one root, specific subclasses.

Every error raised for bad input derives from :class:`CcikError` and from the
matching built-in (``ValueError`` or ``TypeError``), so callers can catch
either. Messages say what was expected and what was given.
"""

from __future__ import annotations


class CcikError(Exception):
    """Root of every exception raised by ccik."""


class InputTypeError(CcikError, TypeError):
    """An argument has the wrong type (e.g. a string where numbers are expected)."""


class ShapeError(CcikError, ValueError):
    """An array has the wrong shape or the wrong number of segments."""


class NonFiniteError(CcikError, ValueError):
    """An array contains NaN or infinity where finite values are required."""


class InvalidLengthError(CcikError, ValueError):
    """A segment length is not strictly positive, or outside the range the arithmetic holds
    (``ccik.robot.LENGTH_RANGE``)."""


class InvalidConfigurationError(CcikError, ValueError):
    """A configuration bends a segment farther than the kinematics can evaluate in double
    precision (``|kappa_i l_i|`` above 1e100 rad; above 1e6 rad for a start ``kappa0``),
    or a twist rotates by more than 1e6 rad."""


class InvalidTransformError(CcikError, ValueError):
    """A 4x4 matrix is not a rigid transform (rotation with det +1, last row [0 0 0 1])."""


class InvalidOptionError(CcikError, ValueError):
    """A solver or study option is outside its valid range."""


class UnknownMethodError(CcikError, ValueError):
    """An IK method name is not in the registry."""


class RobotFileError(CcikError, ValueError):
    """A robot description file is missing, malformed or describes an invalid robot."""


class SceneFileError(CcikError, ValueError):
    """A scene file is missing, malformed or describes an invalid obstacle."""


class StudyError(CcikError):
    """Base of the errors of the statistical study (configuration, storage, executors)."""


class ProtocolMismatchError(StudyError, ValueError):
    """A results directory holds data of a different protocol."""


class ClusterConnectionError(StudyError, ConnectionError):
    """A Dask cluster could not be reached."""


class MissingExtraError(CcikError, ImportError):
    """An optional part of ccik needs a package that is not installed (its extra)."""


class ConcurrentUseError(CcikError, RuntimeError):
    """A :class:`ccik.Solver` was called from a second thread while it was solving (it
    keeps one solve's buffers: one solver per thread)."""
