"""The natural logarithm and the sine and cosine of a small angle without a branch or a call,
so that a compiled loop of them vectorises, and with the same bits on every machine (IEEE
arithmetic only: no libm, whose last bit differs between libraries and vector variants).

Both are the algorithms of fdlibm (Sun Microsystems, 1993; freely distributable, the basis of
most C libraries' ``log``, ``sin`` and ``cos``): ``e_log.c`` for the logarithm and
``k_sin.c`` / ``k_cos.c`` for |x| <= pi / 4, with their minimax coefficients. The logarithm's
error is below 1 ulp; the sine's below 1 ulp and the cosine's (the short form of ``k_cos.c``,
without its correction for |x| > 0.3) below 2 ulp (``tests/test_counter_rng.py`` measures
both against the C library on grids). A loop that calls them must be compiled with
``error_model="numpy"``: numba's default model checks each float division for zero, a branch
that stops the loop from vectorising.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic


def _bit_cast(result, argument, llvm_type):
    """An intrinsic reading a value's 64 bits as another type (a bit cast: free, and
    vectorisable)."""
    def typer(typingctx, x):  # noqa: ARG001 - numba's intrinsic signature
        def codegen(context, builder, signature, args):  # noqa: ARG001
            return builder.bitcast(args[0], llvm_type)
        return result(argument), codegen
    return intrinsic(typer)


float_bits = cast(Callable[[float], int], _bit_cast(types.int64, types.float64, ir.IntType(64)))
"""The IEEE-754 bits of a float64 as an int64, in compiled code (a bit cast: free, and
vectorisable)."""
bits_float = cast(Callable[[int], float], _bit_cast(types.float64, types.int64, ir.DoubleType()))
"""The float64 whose IEEE-754 bits are the int64 argument, in compiled code (the inverse
bit cast)."""


# fdlibm e_log.c: ln 2 split in a high part with trailing zeros and the rest; the minimax
# coefficients of R(s) ~ log(1 + f) - 2 s + s R on |s| < 0.1716 (s = f / (2 + f))
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_LG1 = 6.666666666666735130e-01
_LG2 = 3.999999999940941908e-01
_LG3 = 2.857142874366239149e-01
_LG4 = 2.222219843214978396e-01
_LG5 = 1.818357216161805012e-01
_LG6 = 1.531383769920937332e-01
_LG7 = 1.479819860511658591e-01
# fdlibm k_sin.c and k_cos.c: minimax coefficients on [-pi / 4, pi / 4]
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(inline="always")
def log_positive(x):
    """ln x for a positive normal float64 ``x`` (fdlibm ``e_log.c`` without its special cases):
    x = 2^k (1 + f) with sqrt(2) / 2 <= 1 + f < sqrt(2), then with s = f / (2 + f),
    ln(1 + f) = f - (f^2 / 2 - s (f^2 / 2 + R(s))) and ln x = k ln 2 + ln(1 + f), ln 2 in two
    parts so that k ln 2 is exact."""
    b = float_bits(x)
    k = (b >> np.int64(52)) - np.int64(1023)
    mantissa = b & np.int64(0x000FFFFFFFFFFFFF)
    # 0x100000 where 1 + f >= sqrt(2) (the high word's test of e_log.c): halve, k + 1
    i = ((mantissa >> np.int64(32)) + np.int64(0x95F64)) & np.int64(0x100000)
    m = bits_float(mantissa | ((i ^ np.int64(0x3FF00000)) << np.int64(32)))
    k = k + (i >> np.int64(20))
    f = m - 1.0
    hfsq = 0.5 * f * f
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7))) + w * (_LG2 + w * (_LG4 + w * _LG6))
    dk = float(k)
    return dk * _LN2_HI - ((hfsq - (s * (hfsq + r) + dk * _LN2_LO)) - f)


@njit(inline="always")
def sin_cos_small(x):
    """(sin x, cos x) for |x| <= pi / 4 (fdlibm ``k_sin.c``, ``k_cos.c``): x + x^3 (S1 + x^2
    P(x^2)) and 1 - (x^2 / 2 - x^4 Q(x^2))."""
    z = x * x
    sine = x + z * x * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    r = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    return sine, 1.0 - (0.5 * z - z * r)
