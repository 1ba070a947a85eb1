"""The one compiled copy of the Chebyshev routines the exact engine needs in its hot loops.

numba cannot call :mod:`numpy.polynomial.chebyshev`, and the panel analysis
and the Newton inversion (:mod:`softbond.relaxation.exact`) evaluate a
series thousands of times per curve, where numpy's per-call overhead would
dominate. So these are the compiled equivalents of ``chebder``,
``chebint(lbnd=-1)``, ``chebval`` and ``chebvander`` (at one x) for 1-D arrays (tested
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


@jit(nogil=True, inline="always")  # inlined: no array reference counting per call
def cheb_basis(x, out):
    """T_0(x) ... T_{n-1}(x) into out (n = out.shape[0]; numpy's ``chebvander`` at one x).

    By the doubling identities T_2k = 2T_k² - 1 and T_2k+1 = 2T_k T_k+1 - x, so
    the chain of dependent operations is ~log2(n) deep rather than n (as in
    Clenshaw's recurrence): several series evaluated at the same x then cost
    one basis and a dot product each (the inversion's Newton steps).
    """
    n = out.shape[0]
    out[0] = 1.0
    if n > 1:
        out[1] = x
    for k in range(2, n):
        h = k // 2
        if k % 2 == 0:
            out[k] = 2.0 * out[h] * out[h] - 1.0
        else:
            out[k] = 2.0 * out[h] * out[h + 1] - x
