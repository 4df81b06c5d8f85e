"""Arrays over a caller's buffer without reference counting (the workspace's views).

A slice of an array in compiled code holds a reference to its parent, updated
atomically when the slice is made and dropped (about 20 ns each, measured); a solve
carves about a hundred scratch arrays per target. :func:`view` makes them with
``numba.carray`` over the buffer's address instead: no reference, so the buffer must
outlive them (the callers pass it in from a frame that holds it for the whole solve).
"""

from numba import njit, types
from numba.extending import intrinsic
from numba.np.numpy_support import carray


def _pointer_to(dtype: types.Type) -> object:
    """An intrinsic taking an address (an integer) as a pointer to ``dtype``."""

    @intrinsic
    def pointer(typingctx, address):
        sig = types.CPointer(dtype)(types.uintp)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(dtype)))

        return sig, codegen

    return pointer


_float_pointer = _pointer_to(types.float64)
_int_pointer = _pointer_to(types.int64)


@njit(cache=True, inline="always")
def address(buf):
    """The address of ``buf``'s first element (taken once: each ``buf.ctypes`` costs a
    reference update)."""
    return buf.ctypes.data


@njit(cache=True, inline="always")
def view(base, at, shape):
    """``buf[at:at + prod(shape)].reshape(shape)`` for ``base = address(buf)``, without
    a reference to ``buf``."""
    return carray(_float_pointer(base + 8 * at), shape)


@njit(cache=True, inline="always")
def int_view(base, at, shape):
    """:func:`view` of an int64 buffer."""
    return carray(_int_pointer(base + 8 * at), shape)
