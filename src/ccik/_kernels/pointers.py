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


@intrinsic
def _float_pointer(typingctx, address):
    """The address (an integer) as a float64 pointer."""
    sig = types.CPointer(types.float64)(types.uintp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))

    return sig, codegen


@intrinsic
def _int_pointer(typingctx, address):
    """The address (an integer) as an int64 pointer."""
    sig = types.CPointer(types.int64)(types.uintp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int64)))

    return sig, codegen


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
