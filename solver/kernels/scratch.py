"""Per-thread scratch arrays on the stack.

Small temporaries allocated with np.empty live on the heap, and LLVM cannot prove that they do
not alias the mesh arrays: it then reloads them and gives up most vectorisation. Putting them
on the stack (an LLVM `alloca`) fixes that; measured 1.3-1.5x on this cycle
(shared/research/kernel_speed.md, point 8).
"""
import numba
from numba.core import cgutils, types
from numba.extending import intrinsic


def _make_stack_alloc(dtype):
    @intrinsic(prefer_literal=True)
    def stack_alloc(typingctx, count):
        if not isinstance(count, types.IntegerLiteral):
            return None

        def codegen(context, builder, signature, args):
            return cgutils.alloca_once(builder, context.get_value_type(dtype), size=count.literal_value)
        return types.CPointer(dtype)(count), codegen
    return stack_alloc


stack_f8 = _make_stack_alloc(types.float64)


@numba.njit(inline="always", cache=True)
def stack_array_3x8():
    return numba.carray(stack_f8(24), (3, 8))


@numba.njit(inline="always", cache=True)
def stack_array_3x3():
    return numba.carray(stack_f8(9), (3, 3))


@numba.njit(inline="always", cache=True)
def stack_array_8():
    return numba.carray(stack_f8(8), (8,))
