"""The one compiled copy of the Chebyshev routines the exact engine needs in its hot loops.

numba cannot call :mod:`numpy.polynomial.chebyshev`, and the panel analysis
and the Newton inversion (:mod:`softbond.relaxation.exact`) evaluate a
series thousands of times per curve, where numpy's per-call overhead would
dominate. So these three are the compiled equivalents of ``chebder``,
``chebint(lbnd=-1)`` and ``chebval`` for 1-D coefficient arrays (tested
against numpy's in tests/test_relaxation.py); outside compiled code the
package calls numpy's own.
"""

from __future__ import annotations

import numpy as np

from .._numba import jit


@jit(nogil=True)
def clenshaw(c, x):
    """Chebyshev series c (1-D) at the scalar x (numpy's ``chebval``)."""
    b1 = 0.0
    b2 = 0.0
    for j in range(c.shape[0] - 1, 0, -1):
        b1, b2 = 2.0 * x * b1 - b2 + c[j], b1
    return x * b1 - b2 + c[0]


@jit(nogil=True)
def cheb_der(c):
    """Derivative of a Chebyshev series, same length (numpy's ``chebder``, zero-padded)."""
    c = c.copy()
    n = c.shape[0] - 1
    der = np.zeros(c.shape[0])
    for j in range(n, 2, -1):
        der[j - 1] = (2 * j) * c[j]
        c[j - 2] += (j * c[j]) / (j - 2)
    if n > 1:
        der[1] = 4 * c[2]
    if n > 0:  # a constant's derivative is 0 (and c[1] does not exist: numba does not check)
        der[0] = c[1]
    return der


@jit(nogil=True)
def cheb_int(c):
    """Antiderivative of a Chebyshev series, zero at x = -1 (numpy's ``chebint(c, lbnd=-1)``)."""
    n = c.shape[0]
    tmp = np.zeros(n + 1)
    tmp[1] = c[0]
    if n > 1:
        tmp[2] = c[1] / 4
    for j in range(2, n):
        tmp[j + 1] = c[j] / (2 * (j + 1))
        tmp[j - 1] -= c[j] / (2 * (j - 1))
    tmp[0] -= clenshaw(tmp, -1.0)
    return tmp
