"""Quintic (Wendland C2) kernel of the paper, eq. (2.5), in two dimensions.

    W(r, h) = 7 / (4 pi h^2) (1 - q/2)^4 (2 q + 1),   q = |r| / h,   support |r| < 2h.

Its gradient is written as grad_a W_ab = F(r_ab) r_ab with

    F(r) = (1/r) dW/dr = -35 / (4 pi h^4) (1 - q/2)^3,

which has no 1/r singularity, so pair loops never divide by r.
"""
import math

import numba

SIGMA = 7.0 / (4.0 * math.pi)


@numba.njit(cache=True, inline="always")
def w(r, h):
    """W(r, h), eq. (2.5); zero for r >= 2h."""
    q = r * (1.0 / h)       # 1/h is hoisted out of pair loops; a division per pair is not
    t = max(1.0 - 0.5 * q, 0.0)   # no branch: pair loops need not test the support
    return SIGMA / (h * h) * t * t * t * t * (2.0 * q + 1.0)


@numba.njit(cache=True, inline="always")
def grad_factor(r, h):
    """F(r) = W'(r)/r, so that grad_a W_ab = F(|r_ab|) r_ab; zero for r >= 2h."""
    return grad_factor_of(r, 1.0 / h, grad_coef(h))


@numba.njit(cache=True, inline="always")
def grad_coef(h):
    """-35 / (4 pi h^4), the factor of F."""
    return -5.0 * SIGMA / (h * h * h * h)


@numba.njit(cache=True, inline="always")
def grad_factor_of(r, inv_h, coef):
    """F(r) from 1/h and ``grad_coef(h)``, for loops compiled with reassociation (which may
    otherwise move a division by h into the loop)."""
    t = max(1.0 - 0.5 * (r * inv_h), 0.0)
    return coef * (t * t * t)
