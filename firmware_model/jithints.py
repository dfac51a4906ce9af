"""Branch hints for the jitted kernels: ``likely(c)`` and ``unlikely(c)`` are ``c``, and tell
LLVM that the branch they guard is predictable, so that it stays a branch.

Without a hint LLVM turns a cheap two-way pick such as ``min(max(x, lo), hi)`` into selects
(``vmaxsd``/``vminsd``), which put the comparisons on the data path: the result waits for
them.  A predicted branch takes them off it, which shortens a serial chain of dependent
operations such as the realistic plant's sub-step (``tools/bench_firmware.py --breakdown``).
The values are the same: both sides of the branch are the expressions the select chose
between; only how the machine picks one differs.  In plain Python (``NUMBA_DISABLE_JIT=1``)
the hints are identity functions.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic, overload


def likely(cond: bool) -> bool:
    """``cond``, usually true (jitted: ``llvm.expect``)."""
    return cond


def unlikely(cond: bool) -> bool:
    """``cond``, usually false (jitted: ``llvm.expect``)."""
    return cond


def _expect(expected: bool) -> Any:
    @intrinsic
    def expect(typingctx: Any, cond: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            i1 = ir.IntType(1)
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(i1, [i1, i1]), "llvm.expect.i1"
            )
            return builder.call(fn, [args[0], ir.Constant(i1, int(expected))])

        return types.boolean(types.boolean), codegen

    return expect


_expect_true = _expect(True)
_expect_false = _expect(False)


@overload(likely, inline="always")
def _likely(cond: Any) -> Any:
    def impl(cond: Any) -> Any:  # the same parameters as _likely, as numba requires
        return _expect_true(cond)

    return impl


@overload(unlikely, inline="always")
def _unlikely(cond: Any) -> Any:
    def impl(cond: Any) -> Any:
        return _expect_false(cond)

    return impl
