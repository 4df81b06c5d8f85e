"""ccik: robust, fast inverse kinematics of multi-segment constant-curvature continuum robots.

Public API (shapes are documented on each function):

- :class:`Robot`: forward kinematics, frames, backbone points and the analytic Jacobian;
  limits (bending, curvature, extensible lengths), actuators (:class:`Tendons`,
  :class:`Bellows`) and robot files (``Robot.from_file``, ``Robot.to_file``).
- :func:`solve`, :func:`solve_batch`: IK by ccik's ``"lm"`` (``"auto"``) and the
  paper's benchmark Jacobian (``"jacobian"``), damped least squares (``"dls"``) and
  Virtual-Variable-Length (``"vvl"``) methods, with :class:`SolveOptions` (parts
  :class:`DLSOptions`, :class:`VVLOptions`, :class:`LMOptions`); results are
  :class:`IKResult` / :class:`BatchResult`.
- :class:`Solver`: a robot, method and options checked once, for control loops
  (``step``), paths (``track`` -> :class:`TrackResult`), several solutions
  (``solve_all``) and redundancy resolution (:class:`LeastBending`, :class:`NearestTo`);
  :func:`solve_all` for one target.
- :class:`Scene` of obstacles (:class:`Sphere`, :class:`Capsule`, :class:`Box`,
  :class:`HalfSpace`, :class:`Mesh`; scene files) and the body's clearance (``Robot.clearance``,
  ``Robot.closest``), the body being the tube of ``Robot.radius``.
- :func:`pose_error`: the paper's ``e_V = |log(T_D T_e^-1)|``.
- :mod:`ccik.se3`: SE(3) with twists ``[omega; v]``.
- Exceptions derive from :class:`CcikError`.
"""

from ccik import se3
from ccik.actuators import Bellows, Tendons
from ccik.errors import (
    CcikError,
    ClusterConnectionError,
    ConcurrentUseError,
    InputTypeError,
    InvalidConfigurationError,
    InvalidLengthError,
    InvalidOptionError,
    InvalidTransformError,
    NonFiniteError,
    ProtocolMismatchError,
    RobotFileError,
    SceneFileError,
    ShapeError,
    StudyError,
    UnknownMethodError,
)
from ccik.pose_error import pose_error
from ccik.robot import Robot
from ccik.scene import Box, Capsule, Closest, HalfSpace, Mesh, Scene, Sphere
from ccik.solvers.ends import EndsResult, EndTarget, solve_ends
from ccik.solvers.methods import METHODS, Method, get_method, method_names
from ccik.solvers.options import DLSOptions, LMOptions, SolveOptions, VVLOptions
from ccik.solvers.redundancy import LeastBending, NearestTo
from ccik.solvers.result import BatchHistory, BatchResult, IKHistory, IKResult, Step
from ccik.solvers.solve import solve, solve_all, solve_batch
from ccik.solvers.solver import Solver
from ccik.solvers.status import Status
from ccik.solvers.targets import pointing_target
from ccik.solvers.tracking import TrackResult

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "BatchHistory",
    "BatchResult",
    "Bellows",
    "Box",
    "Capsule",
    "CcikError",
    "Closest",
    "ClusterConnectionError",
    "ConcurrentUseError",
    "DLSOptions",
    "EndTarget",
    "EndsResult",
    "HalfSpace",
    "IKHistory",
    "IKResult",
    "InputTypeError",
    "InvalidConfigurationError",
    "InvalidLengthError",
    "InvalidOptionError",
    "InvalidTransformError",
    "LMOptions",
    "LeastBending",
    "Mesh",
    "Method",
    "NearestTo",
    "NonFiniteError",
    "ProtocolMismatchError",
    "Robot",
    "RobotFileError",
    "Scene",
    "SceneFileError",
    "ShapeError",
    "SolveOptions",
    "Solver",
    "Sphere",
    "Status",
    "Step",
    "StudyError",
    "Tendons",
    "TrackResult",
    "UnknownMethodError",
    "VVLOptions",
    "get_method",
    "method_names",
    "pointing_target",
    "pose_error",
    "se3",
    "solve",
    "solve_all",
    "solve_batch",
    "solve_ends",
]
