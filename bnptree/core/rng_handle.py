"""A ``numpy.random.Generator`` passed to compiled kernels as a handle: five integers (its
bit generator's state address and its ``next_*`` function pointers, from the bit
generator's own ``ctypes`` interface) that :func:`as_generator` turns back into numba's
Generator inside the kernel.

Numba unboxes a Generator argument by looking these up through ``ctypes`` on every call
(about 12 us, against 1 us for a tuple of integers); a handle is looked up once per
Generator. The kernel draws from the same bit generator state as the Generator itself, so
the stream is NumPy's own and the Generator is left where the kernel left it (tested). A
kernel that takes ``rng`` starts with ``rng = as_generator(rng)`` and so accepts either.
"""

from __future__ import annotations

import ctypes
from collections import OrderedDict

import numpy as np
from numba import typeof, types
from numba.core import cgutils
from numba.core.datamodel import default_manager
from numba.extending import intrinsic, overload

__all__ = ["HANDLES", "as_generator", "handle"]

_GENERATOR = typeof(np.random.default_rng(0))
_FIELDS = ("state_address", "state", "fnptr_next_uint64", "fnptr_next_uint32",
           "fnptr_next_double")


def _bit_generator_type():
    """numba's bit generator type, if its data model has the fields this module fills."""
    try:
        from numba.np.random.generator_core import _bit_gen_type
    except ImportError:
        return None
    names = set(default_manager.lookup(_bit_gen_type)._fields)
    return _bit_gen_type if names == {*_FIELDS, "parent", "bit_generator"} else None


_bit_gen_type = _bit_generator_type()
# False where this numba lays its Generator out otherwise: kernels are then passed the
# Generator itself
HANDLES = _bit_gen_type is not None
# the Generators of recent handles, held so that an id is not reused while its handle is
# cached (a handle is addresses inside its Generator's bit generator)
_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 64


def handle(rng: np.random.Generator) -> tuple:
    """The handle of ``rng`` (cached for the most recent Generators); ``rng`` itself where
    handles are not available (:data:`HANDLES`)."""
    if not HANDLES:
        return rng
    key = id(rng)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is rng:
        return hit[1]
    c = rng.bit_generator.ctypes

    def address(f):
        return ctypes.cast(f, ctypes.c_void_p).value

    h = (int(c.state_address), int(c.state.value), address(c.next_uint64),
         address(c.next_uint32), address(c.next_double))
    _CACHE[key] = (rng, h)
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return h


@intrinsic
def _from_handle(typingctx, h):
    """numba's Generator from a handle (no Python object behind it: kernels draw from it
    and pass it on, never return it)."""
    if not (isinstance(h, types.UniTuple) and h.count == len(_FIELDS)
            and isinstance(h.dtype, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        bits = cgutils.create_struct_proxy(_bit_gen_type)(context, builder)
        for j, name in enumerate(_FIELDS):
            value = builder.extract_value(args[0], j)
            setattr(bits, name, context.cast(builder, value, h.dtype, types.uintp))
        bits.bit_generator = context.get_constant(types.uintp, 0)
        null_object = cgutils.get_null_value(context.get_value_type(types.pyobject))
        bits.parent = null_object
        gen = cgutils.create_struct_proxy(sig.return_type)(context, builder)
        gen.bit_generator = bits._getvalue()
        gen.meminfo = cgutils.get_null_value(
            context.get_value_type(types.MemInfoPointer(types.voidptr)))
        gen.parent = null_object
        return gen._getvalue()

    return _GENERATOR(h), codegen


def as_generator(rng):
    """``rng`` as a Generator inside a kernel: a Generator as it is, a handle converted."""
    return rng


@overload(as_generator)
def _as_generator(rng):
    if isinstance(rng, types.NumPyRandomGeneratorType):
        return lambda rng: rng
    if isinstance(rng, types.UniTuple):
        return lambda rng: _from_handle(rng)
    return None
