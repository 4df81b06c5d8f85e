"""One look for every figure: a colour-blind-safe palette (Okabe and Ito), one colour
per method everywhere, labels readable when printed."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, Literal, ParamSpec, TypeVar

import matplotlib
from matplotlib.figure import Figure

OKABE_ITO = {
    "orange": "#E69F00", "sky": "#56B4E9", "green": "#009E73", "yellow": "#F0E442",
    "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7", "black": "#000000",
    "grey": "#999999",
}
METHOD_COLORS = {
    "jacobian": OKABE_ITO["blue"],
    "dls": OKABE_ITO["orange"],
    "vvl": OKABE_ITO["purple"],
    "lm": OKABE_ITO["black"],
}
TARGET_COLOR = OKABE_ITO["green"]
FAILURE_COLOR = OKABE_ITO["vermillion"]
SUCCESS_COLOR = OKABE_ITO["sky"]
LineStyle = Literal["-", "--", ":", "-."]
TOL_STYLES: dict[int, LineStyle] = {0: "-", 1: "--", 2: ":", 3: "-."}
"""Line style by position of the tolerance in the protocol."""

RC: dict[str, Any] = {
    "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "figure.dpi": 110, "savefig.dpi": 150,
    "axes.spines.top": False, "axes.spines.right": False, "axes.grid": True,
    "grid.alpha": 0.3,
}


def method_color(name: str) -> str:
    """The method's colour (a grey for methods without one)."""
    return METHOD_COLORS.get(name, OKABE_ITO["grey"])


P = ParamSpec("P")
R = TypeVar("R")


def styled(draw: Callable[P, R]) -> Callable[P, R]:
    """Run a figure function under the report's rc settings, leaving the caller's
    global matplotlib settings untouched."""

    @functools.wraps(draw)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with matplotlib.rc_context(RC):  # type: ignore[arg-type]
            return draw(*args, **kwargs)

    return wrapper


def new_figure(width: float, height: float) -> Figure:
    """A figure not tied to any GUI backend (rendered with Agg when saved)."""
    return Figure(figsize=(width, height), layout="constrained")
