"""A multi-segment constant-curvature continuum robot."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._jit import announce_compilation
from ccik._kernels import kinematics_batch
from ccik._validation import int_option, positive_lengths, segment_array
from ccik.errors import ShapeError

FloatArray = NDArray[np.float64]


class Robot:
    """A chain of n constant-curvature segments with nominal lengths ``L``.

    Segment i has curvature ``kappa_i`` (1 / length unit), bending-plane
    angle ``phi_i`` (rad, from the x axis of the segment's base frame) and
    length ``l_i``; its bending angle is ``theta_i = kappa_i l_i``. Its strain
    twist is ``V_i = l_i [kappa_i R(phi_i) e_y ; e_z]`` and the end-effector
    pose is ``T_e = exp(V_1) ... exp(V_n)`` in the base frame, whose z axis
    is the straight backbone.

    Any length unit works (metres, millimetres, L = 1) as long as targets use
    the same one: the IK kernel works in lengths divided by
    :attr:`length_unit`, so scaling a robot and its targets by s scales the
    solution's lengths by s and its curvatures by 1/s and changes nothing
    else, and the default tolerances are relative to :attr:`total_length`.

    Methods taking ``kappa``, ``phi`` (and ``lengths``) accept arrays of
    shape ``(..., n)`` with broadcastable leading batch axes. ``lengths=None``
    means the nominal ``L``; other lengths evaluate the virtual-variable-length
    model of the paper.
    """

    def __init__(self, lengths: ArrayLike) -> None:
        L = positive_lengths(lengths, "lengths")
        if L.ndim != 1 or L.size == 0:
            raise ShapeError(
                f"lengths must be a 1-D array of n >= 1 segment lengths; got shape {L.shape}")
        L.flags.writeable = False
        self._lengths = L
        self._total_length = float(L.sum())
        self._length_unit = float(L.mean())

    @property
    def lengths(self) -> FloatArray:
        """Nominal segment lengths ``L`` (n,), read-only."""
        return self._lengths

    @property
    def total_length(self) -> float:
        """Sum of the nominal lengths: the robot's size, the reference of the default
        position tolerance of the IK."""
        return self._total_length

    @property
    def length_unit(self) -> float:
        """Mean nominal segment length: the unit in which the IK kernel measures lengths
        (1 for the paper's unit segments, where its e_V is unchanged)."""
        return self._length_unit

    @property
    def n_segments(self) -> int:
        """Number of segments n."""
        return int(self._lengths.size)

    def __repr__(self) -> str:
        return f"Robot(lengths={self._lengths.tolist()!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Robot) and np.array_equal(self._lengths, other._lengths)

    def __hash__(self) -> int:
        return hash(self._lengths.tobytes())

    def configuration(self, kappa: ArrayLike, phi: ArrayLike,
                      lengths: ArrayLike | None = None) -> FloatArray:
        """Checked configurations ``x = [kappa, phi, lengths]`` of shape (..., 3n)."""
        n = self.n_segments
        k = segment_array(kappa, "kappa", n)
        p = segment_array(phi, "phi", n)
        if lengths is None:
            ell = self._lengths
        else:
            ell = segment_array(lengths, "lengths", n)
            positive_lengths(ell, "lengths")
        try:
            k, p, ell = np.broadcast_arrays(k, p, ell)
        except ValueError as exc:
            raise ShapeError(
                f"kappa, phi and lengths must have broadcastable leading axes; got shapes "
                f"{np.shape(k)}, {np.shape(p)} and {np.shape(ell)}") from exc
        return np.concatenate([k, p, ell], axis=-1)

    def _flat(self, kappa: ArrayLike, phi: ArrayLike,
              lengths: ArrayLike | None) -> tuple[FloatArray, tuple[int, ...]]:
        x = self.configuration(kappa, phi, lengths)
        return np.ascontiguousarray(x.reshape(-1, 3 * self.n_segments)), x.shape[:-1]

    def frames(self, kappa: ArrayLike, phi: ArrayLike,
               lengths: ArrayLike | None = None) -> FloatArray:
        """Frames ``T_1 .. T_n`` at the end of every segment, shape (..., n, 4, 4)."""
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        out = np.empty((x.shape[0], n, 4, 4))
        announce_compilation(kinematics_batch.frames_batch, "the forward kinematics")
        kinematics_batch.frames_batch(x, n, out)
        return out.reshape((*lead, n, 4, 4))

    def fk(self, kappa: ArrayLike, phi: ArrayLike,
           lengths: ArrayLike | None = None) -> FloatArray:
        """End-effector pose ``T_e = exp(V_1) ... exp(V_n)``, shape (..., 4, 4)."""
        return self.frames(kappa, phi, lengths)[..., -1, :, :]

    def jacobian(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                 *, wrt_lengths: bool = False) -> FloatArray:
        """Spatial Jacobian ``J_new = [J_kappa J_phi (J_l)]``, shape (..., 6, 2n or 3n).

        Rows are the spatial twist ``[omega; v]`` of ``dT_e T_e^-1`` (base
        frame); columns are ordered ``[kappa_1..kappa_n, phi_1..phi_n]`` and,
        with ``wrt_lengths=True``, ``l_1..l_n`` (the paper's ``x_new``).
        Closed form, exact at kappa = 0 (see ``ccik._kernels.segment``).
        """
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        cols = 3 * n if wrt_lengths else 2 * n
        out = np.empty((x.shape[0], 6, cols))
        announce_compilation(kinematics_batch.jacobian_batch, "the Jacobian")
        kinematics_batch.jacobian_batch(x, n, cols, out)
        return out.reshape((*lead, 6, cols))

    def backbone(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                 *, points_per_segment: int = 33) -> FloatArray:
        """Points along every arc in the base frame, shape (..., n, points_per_segment, 3).

        Point j of segment i lies at arc length ``j / (points_per_segment - 1) * l_i``
        from the segment's base; the first point of segment i + 1 equals the
        last point of segment i.
        """
        pts = int_option(points_per_segment, "points_per_segment", low=2)
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        out = np.empty((x.shape[0], n, pts, 3))
        announce_compilation(kinematics_batch.backbone_batch, "the backbone points")
        kinematics_batch.backbone_batch(x, n, pts, out)
        return out.reshape((*lead, n, pts, 3))
