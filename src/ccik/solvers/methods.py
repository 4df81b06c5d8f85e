"""The registry of IK methods, looked up by name.

Each method is an id of the compiled kernel; callers (``solve``, ``solve_batch``,
the study, the benchmark) only ever go through this registry. Adding a method
means four things:

1. an id (and, if its structure differs, a predicate) in ``ccik/_kernels/solve/methods.py``;
2. its update rule in ``ccik/_kernels/solve/steps.py``, chosen in ``step_rule`` (and, for a
   new kind of step, a function beside ``wide_step`` and ``tall_step``);
3. a registry entry here;
4. if it has options of its own, an options part of :class:`ccik.SolveOptions`
   (``ccik/solvers/options.py``) written into the kernel's ``PARAM_*`` layout
   (``ccik/_kernels/solve/params.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from ccik._kernels.solve import methods as _kernel
from ccik.errors import InvalidOptionError, UnknownMethodError

if TYPE_CHECKING:
    from ccik.robot import Robot

DEFAULT_METHOD = "auto"
"""The method every entry point uses unless told otherwise (an alias of the recommended
method, :func:`get_method` resolves it)."""


@dataclass(frozen=True)
class Method:
    """An IK method of the registry."""

    name: str
    """Name used by ``solve(..., method=name)`` and the study."""
    kernel_id: int
    """Branch of the compiled kernel that implements it."""
    uses_virtual_lengths: bool
    """Whether the lengths vary during the solve (they start at ``vvl.length_ratio * L``)."""

    def supports(self, robot: Robot) -> bool:
        """Whether this method can solve ``robot`` (every method solves every task; one
        with virtual lengths cannot solve extensible segments, whose lengths are unknowns
        of their own)."""
        return not (self.uses_virtual_lengths and bool(robot.extensible.any()))

    def check(self, robot: Robot) -> None:
        """Raise :class:`ccik.InvalidOptionError` if this method cannot solve ``robot``."""
        if not self.supports(robot):
            raise InvalidOptionError(
                f"method {self.name!r} varies virtual lengths and cannot solve a robot with "
                f"extensible segments (length_limits); use "
                f"{', '.join(repr(m) for m in names_for(robot))}")


_REGISTRY: dict[str, Method] = {}
_ALIASES: dict[str, str] = {}


def register(method: Method) -> Method:
    """Add ``method`` to the registry (its name must be new)."""
    if method.name in _REGISTRY:
        raise ValueError(f"method {method.name!r} is already registered")
    _REGISTRY[method.name] = method
    return method


def alias(name: str, target: str) -> None:
    """Make ``name`` another name of the registered method ``target``."""
    get_method(target)
    _ALIASES[name] = target


def get_method(name: str) -> Method:
    """The method called (or aliased) ``name``; :class:`UnknownMethodError` otherwise."""
    if isinstance(name, str) and name in _ALIASES:
        name = _ALIASES[name]
    if not isinstance(name, str) or name not in _REGISTRY:
        aliases = ", ".join(f"{a} (= {t})" for a, t in _ALIASES.items())
        raise UnknownMethodError(
            f"unknown IK method {name!r}; valid methods are: {', '.join(method_names())}"
            + (f", and {aliases}" if aliases else ""))
    return _REGISTRY[name]


def method_names() -> tuple[str, ...]:
    """Names of all registered methods, in registration order."""
    return tuple(_REGISTRY)


def names_for(robot: Robot) -> tuple[str, ...]:
    """Names of the registered methods that can solve ``robot``, in registration order."""
    return tuple(name for name, m in _REGISTRY.items() if m.supports(robot))


METHODS = MappingProxyType(_REGISTRY)
"""Read-only view of the registry: name -> :class:`Method`."""

register(Method("jacobian", _kernel.METHOD_JACOBIAN, False))
"""The paper's benchmark Jacobian: ``dx = beta J^+ V_D`` over ``x = [kappa; phi]``."""
register(Method("dls", _kernel.METHOD_DLS, False))
"""Damped least squares: ``dx = beta J^T (J J^T + lambda^2 I)^-1 V_D``."""
register(Method("vvl", _kernel.METHOD_VVL, True))
"""Virtual variable length: ``dx = beta J_a^+ [V_D; L - l]`` over ``x = [kappa; phi; l]``."""
register(Method("lm", _kernel.METHOD_LM, False))
"""Beyond the paper: Levenberg-Marquardt with error-scaled damping, bounded bending and
seeded restarts."""
alias(DEFAULT_METHOD, "lm")
"""``auto`` names the recommended method."""
