"""The matrix Fisher distribution on SO(3) (docs/model.md section 10): density
``exp(tr(F^T R)) / c(F)`` with respect to the uniform (Haar) probability measure.

``c(F)`` depends only on F's proper singular values ``s`` (``F = U diag(s) V^T`` with U, V
rotations, the last value carrying the sign of det F) and is the one-dimensional integral

    c(s) = int_{-1}^{1} 1/2 I0((s1 - s2)(1 - u) / 2) I0((s1 + s2)(1 + u) / 2) exp(s3 u) du,

computed here on the log scale with exponentially scaled Bessel functions (evaluated many at
a time, :mod:`bnptree.core.bessel_series`) and Gauss-Legendre panels that halve towards both
ends of the interval, where the integrand concentrates at large s. Draws go through unit
quaternions: with R = U R(q) V^T, ``tr(F^T R)`` is the diagonal quadratic form
``sum_j c_j q_j^2`` in q, a Bingham distribution on the 3-sphere, sampled exactly by
rejection from an angular central Gaussian envelope (Kent, Ganeiber & Mardia 2013). Both
are compiled kernels; draws take normals and uniforms from the caller's
``numpy.random.Generator``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.polynomial import chebyshev
from scipy.special import i0e

from .bessel_series import i0e4
from .rng_handle import as_generator, handle

__all__ = ["bingham_coefficients", "matrix_fisher_logpdf", "matrix_fisher_sample", "mf_draw",
           "mf_draw_logpdf", "mf_draw_pair", "mf_draw_scaled", "mf_log_normaliser",
           "mf_log_normaliser_many", "mf_log_normaliser_pair", "mf_log_normaliser_pairs",
           "mf_log_normaliser_s", "mf_log_normaliser_s_numpy", "pair_log_normaliser",
           "pair_series1", "pair_table", "proper_svd", "proper_svd_numpy",
           "quaternion_to_rotation", "rotation_angle"]

# 8-point Gauss-Legendre nodes and weights on [-1, 1]
_GL_X = np.array([-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                  -0.1834346424956498, 0.1834346424956498, 0.5255324099163290,
                  0.7966664774136267, 0.9602898564975363])
_GL_W = np.array([0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                  0.2223810344533745, 0.1012285362903763])
_PANELS = 60  # panels per half of [-1, 1], halving towards its end: down to 2**-60


_NODES = 2 * _PANELS * _GL_X.size  # the most nodes of one value


@njit(cache=True)
def _half_nodes(end, scale, reach, u, w, n):
    """Nodes and weights (from index n of ``u``, ``w``) for the part of the half of [-1, 1]
    next to ``end`` (+1 or -1) within distance ``reach`` of it, in panels [2^-(k+1), 2^-k] x
    reach of the distance to the end, down to one that the integrand is smooth over
    (narrower than half of its narrowest scale ``scale``), which runs to the end; returns the
    new count."""
    hi = reach
    for _ in range(_PANELS):
        lo = 0.5 * hi
        last = hi < 0.5 * scale
        if last:
            lo = 0.0
        half = 0.5 * (hi - lo)
        mid = 0.5 * (hi + lo)
        for m in range(_GL_X.size):
            u[n] = end * (1.0 - (mid + half * _GL_X[m]))
            w[n] = half * _GL_W[m]
            n += 1
        if last:
            break
        hi = lo
    return n


# parts of [-1, 1] where the integrand is below exp(-_NEGLIGIBLE) of its maximum are left out
_NEGLIGIBLE = 50.0


@njit(cache=True)
def _quadrature(s1, s2, s3, u, w):
    """The quadrature of c(s): nodes and weights into ``u`` and ``w`` (``_NODES`` long),
    and ``(n, a, b, top)``: the node count, ``a = |s1 - s2| / 2``, ``b = |s1 + s2| / 2``
    and the exponent ``top`` that the integrand is scaled by.

    The integrand is at most ``exp(E(u) - top) / 2`` with E linear, so next to the end
    where E is largest only a distance ``_NEGLIGIBLE / |E'|`` matters, and the other half
    only where E comes within ``_NEGLIGIBLE`` of the top."""
    a = 0.5 * abs(s1 - s2)
    b = 0.5 * abs(s1 + s2)
    e_plus, e_minus = 2.0 * b + s3, 2.0 * a - s3  # the exponent at u = 1 and u = -1
    top = max(e_plus, e_minus)
    scale = 1.0 / (1.0 + a + b + abs(s3))
    slope = 0.5 * abs(e_plus - e_minus)  # |E'(u)|
    reach = min(1.0, _NEGLIGIBLE / slope) if slope > 0.0 else 1.0
    first = 1.0 if e_plus >= top else -1.0
    n = _half_nodes(first, scale, reach, u, w, 0)
    if 0.5 * (e_plus + e_minus) - top > -_NEGLIGIBLE:  # the other half
        n = _half_nodes(-first, scale, 1.0, u, w, n)
    return n, a, b, top


@njit(cache=True)
def mf_log_normaliser_s(s1, s2, s3):
    """``log c(s)`` for proper singular values (any order and signs with an even number of
    negatives give the same value), accurate from 0 to beyond 1e8: the integrand times
    ``exp(-top)`` on the nodes of :func:`_quadrature`, four nodes' Bessel values at a time."""
    nodes = np.empty((2, _NODES))
    u, w = nodes[0], nodes[1]
    n, a, b, top = _quadrature(s1, s2, s3, u, w)
    total = 0.0
    for j in range(0, n, 4):  # n is a multiple of the panels' 8 nodes
        # the p's and the q's of four nodes together: each four lie in nearby pieces
        p0, p1, p2, p3 = (a * (1.0 - u[j]), a * (1.0 - u[j + 1]), a * (1.0 - u[j + 2]),
                          a * (1.0 - u[j + 3]))
        q0, q1, q2, q3 = (b * (1.0 + u[j]), b * (1.0 + u[j + 1]), b * (1.0 + u[j + 2]),
                          b * (1.0 + u[j + 3]))
        ip0, ip1, ip2, ip3 = i0e4(p0, p1, p2, p3)
        iq0, iq1, iq2, iq3 = i0e4(q0, q1, q2, q3)
        # (unrolled: a loop over the four indexing the tuples runs at half the speed)
        total += w[j] * 0.5 * ip0 * iq0 * math.exp(p0 + q0 + s3 * u[j] - top)
        total += w[j + 1] * 0.5 * ip1 * iq1 * math.exp(p1 + q1 + s3 * u[j + 1] - top)
        total += w[j + 2] * 0.5 * ip2 * iq2 * math.exp(p2 + q2 + s3 * u[j + 2] - top)
        total += w[j + 3] * 0.5 * ip3 * iq3 * math.exp(p3 + q3 + s3 * u[j + 3] - top)
    return top + math.log(total)


def mf_log_normaliser_s_numpy(s1, s2, s3) -> float:
    """:func:`mf_log_normaliser_s` on the same nodes with scipy's ``i0e`` (its oracle)."""
    u, w = np.empty(_NODES), np.empty(_NODES)
    n, a, b, top = _quadrature(float(s1), float(s2), float(s3), u, w)
    u, w = u[:n], w[:n]
    p, q = a * (1.0 - u), b * (1.0 + u)
    return float(top + np.log(np.sum(w * 0.5 * i0e(p) * i0e(q)
                                     * np.exp(p + q + s3 * u - top))))


@njit(cache=True)
def _sign_canonical(v):
    """v or -v, whichever has its largest-magnitude entry positive."""
    j = 0
    if abs(v[1]) > abs(v[j]):
        j = 1
    if abs(v[2]) > abs(v[j]):
        j = 2
    return -v if v[j] < 0.0 else v


@njit(cache=True)
def _unit_normal(u):
    """The unit vector orthogonal to the unit vector u nearest to the coordinate axis least
    aligned with u."""
    j = 0
    if abs(u[1]) < abs(u[j]):
        j = 1
    if abs(u[2]) < abs(u[j]):
        j = 2
    e = np.zeros(3)
    e[j] = 1.0
    v = e - u[j] * u
    return v / math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)


@njit(cache=True)
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _jacobi_columns(F):
    """One-sided Jacobi (Hestenes): ``(V, norms)`` with the columns of ``F V`` orthogonal
    (V orthogonal) and ``norms`` their lengths."""
    A = np.empty((3, 3))
    V = np.zeros((3, 3))
    for i in range(3):
        V[i, i] = 1.0
        for j in range(3):
            A[i, j] = F[i, j]
    for _ in range(60):
        rotated = False
        for p, q in ((0, 1), (0, 2), (1, 2)):
            alpha = A[0, p] ** 2 + A[1, p] ** 2 + A[2, p] ** 2
            beta = A[0, q] ** 2 + A[1, q] ** 2 + A[2, q] ** 2
            gamma = A[0, p] * A[0, q] + A[1, p] * A[1, q] + A[2, p] * A[2, q]
            if abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                continue
            rotated = True
            zeta = (beta - alpha) / (2.0 * gamma)
            t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
            c = 1.0 / math.sqrt(1.0 + t * t)
            sn = c * t
            for i in range(3):
                ap, aq = A[i, p], A[i, q]
                A[i, p], A[i, q] = c * ap - sn * aq, sn * ap + c * aq
                vp, vq = V[i, p], V[i, q]
                V[i, p], V[i, q] = c * vp - sn * vq, sn * vp + c * vq
        if not rotated:
            break
    norms = np.empty(3)
    for j in range(3):
        norms[j] = math.sqrt(A[0, j] ** 2 + A[1, j] ** 2 + A[2, j] ** 2)
    return V, norms


# singular values closer than this (relative to the largest) are taken as equal
_SVD_TIE = 1e-12


@njit(cache=True)
def proper_svd(F):
    """``(U, s, V)`` with ``F = U diag(s) V^T``, U and V rotations (det +1), ``s[0] >= s[1]
    >= |s[2]|`` and the sign of det F on ``s[2]``.

    The right singular vectors come from one-sided Jacobi (each singular value to full
    relative accuracy; a LAPACK call costs several times more at this size), sorted by
    singular value and made canonical: each distinct one's sign fixed (largest entry
    positive), and within a plane of equal values (to ``_SVD_TIE``) the vector nearest a
    coordinate axis, or V = I when all three are equal. Then ``u0 = F v0 / |F v0|``, u1
    from F v1 orthogonalised against it, ``u2 = u0 x u1`` and ``s_j = u_j . F v_j`` (s2
    carrying det F's sign). So the decomposition does not depend on rounding in F where
    singular values repeat, as they do for the pair parameters ``k1 P + k2 Q``
    (:func:`proper_svd_numpy` is the oracle)."""
    W, norms = _jacobi_columns(F)
    j0, j1, j2 = 0, 1, 2  # the columns in order of decreasing norm (stable)
    if norms[1] > norms[0]:
        j0, j1 = 1, 0
    if norms[2] > max(norms[0], norms[1]):
        j0, j1, j2 = 2, j0, j1
    elif norms[2] > min(norms[0], norms[1]):
        j1, j2 = 2, j1
    n0, n1, n2 = norms[j0], norms[j1], norms[j2]
    v0 = np.array([W[0, j0], W[1, j0], W[2, j0]])
    v1 = np.array([W[0, j1], W[1, j1], W[2, j1]])
    tie = _SVD_TIE * n0
    V = np.zeros((3, 3))
    if n0 == 0.0 or n0 - n2 <= tie:  # F = 0, or F / s0 a rotation (times +-1)
        for i in range(3):
            V[i, i] = 1.0
    else:
        if n0 - n1 <= tie:  # v0, v1 span a plane of equal values: fixed by its normal
            v2 = _sign_canonical(_cross(v0, v1))
            v0 = _unit_normal(v2)
            v1 = _cross(v2, v0)
        elif n1 - n2 <= tie:  # v1, v2 span one: fixed by v0
            v0 = _sign_canonical(v0)
            v1 = _unit_normal(v0)
        else:
            v0 = _sign_canonical(v0)
            v1 = _sign_canonical(v1)
        v2 = _cross(v0, v1)
        V[:, 0], V[:, 1], V[:, 2] = v0, v1, v2
    s = np.zeros(3)
    if n0 == 0.0:
        return np.eye(3), s, V
    U = np.empty((3, 3))
    C = _mul(F, V, False, False)  # columns F v_j
    c0 = C[:, 0].copy()
    u0 = c0 / math.sqrt(c0[0] ** 2 + c0[1] ** 2 + c0[2] ** 2)
    c1 = C[:, 1].copy()
    c1 = c1 - (u0[0] * c1[0] + u0[1] * c1[1] + u0[2] * c1[2]) * u0
    r1 = math.sqrt(c1[0] ** 2 + c1[1] ** 2 + c1[2] ** 2)
    u1 = c1 / r1 if r1 > 1e-300 else _unit_normal(u0)
    u2 = _cross(u0, u1)
    U[:, 0], U[:, 1], U[:, 2] = u0, u1, u2
    for j in range(3):
        s[j] = U[0, j] * C[0, j] + U[1, j] * C[1, j] + U[2, j] * C[2, j]
    return U, s, V


def proper_svd_numpy(F):
    """The oracle of :func:`proper_svd`, from LAPACK's SVD."""
    U, s, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    V = Vt.T.copy()
    du, dv = np.linalg.det(U), np.linalg.det(V)
    if du < 0.0:
        U[:, 2] = -U[:, 2]
    if dv < 0.0:
        V[:, 2] = -V[:, 2]
    if du * dv < 0.0:
        s = s.copy()
        s[2] = -s[2]
    return U, s, V


@njit(cache=True)
def mf_log_normaliser(F):
    """``log c(F)`` of a 3 x 3 matrix parameter."""
    _, s, _ = proper_svd(np.ascontiguousarray(F))
    return mf_log_normaliser_s(s[0], s[1], s[2])


@njit(cache=True)
def mf_log_normaliser_pair(k1, k2, cos_w):
    """``log c(k1 P + k2 Q)`` for rotations P, Q at angle w (``cos_w = (tr(P^T Q) - 1) / 2``)
    and k1, k2 >= 0: ``k1 I + k2 P^T Q`` has the proper singular values ``k1 + k2`` (along
    the axis of P^T Q) and twice ``|k1 + k2 e^{iw}|``, so no decomposition is needed."""
    r2 = k1 * k1 + k2 * k2 + 2.0 * k1 * k2 * min(1.0, max(-1.0, cos_w))
    r = math.sqrt(max(r2, 0.0))
    return mf_log_normaliser_s(r, r, k1 + k2)


@njit(cache=True)
def mf_log_normaliser_pairs(k1, k2, cos_w):
    """:func:`mf_log_normaliser_pair` for each entry of the flat array ``cos_w``."""
    out = np.empty(cos_w.size)
    for n in range(cos_w.size):
        out[n] = mf_log_normaliser_pair(k1, k2, cos_w[n])
    return out


# Chebyshev interpolants of the pair normaliser, one per (k1, k2), or None where the
# interpolant does not reach the quadrature's accuracy (very large concentrations)
_PAIR_TABLES: dict = {}
_PAIR_TOL = 1e-12
_PAIR_DEGREES = (16, 32, 64, 128)


def _pair_table(k1: float, k2: float):
    """``(lo, hi, coefficients)`` of log c(k1 P + k2 Q) as a Chebyshev series in
    r = |k1 + k2 e^{iw}| over [lo, hi] = [|k1 - k2|, k1 + k2], checked against the
    quadrature on 2001 points; None if no degree in ``_PAIR_DEGREES`` is within
    ``_PAIR_TOL``."""
    lo, hi = abs(k1 - k2), k1 + k2
    if hi - lo <= 1e-12 * max(hi, 1.0):  # a constant (k1 or k2 zero)
        return lo, hi, np.array([mf_log_normaliser_s(hi, hi, k1 + k2)])

    def exact(t):
        r = lo + 0.5 * (hi - lo) * (np.asarray(t, dtype=float) + 1.0)
        return np.array([mf_log_normaliser_s(v, v, k1 + k2) for v in np.atleast_1d(r)])

    check = np.linspace(-1.0, 1.0, 2001)
    want = exact(check)
    for deg in _PAIR_DEGREES:
        coef = chebyshev.chebinterpolate(exact, deg)
        if np.max(np.abs(chebyshev.chebval(check, coef) - want)) <= _PAIR_TOL:
            return lo, hi, coef
    return None


@njit(cache=True)
def pair_series1(cos_w, k1, k2, lo, hi, coef):
    """The Chebyshev series of :func:`pair_log_normaliser` at one ``cos_w``, by numpy's
    ``chebval`` recurrence (Clenshaw), operation for operation (``coef`` of two or more
    terms, from :func:`pair_table`)."""
    n = coef.size
    cw = min(max(cos_w, -1.0), 1.0)
    r = math.sqrt(max(k1 * k1 + k2 * k2 + 2.0 * k1 * k2 * cw, 0.0))
    x = min(max((2.0 * r - lo - hi) / (hi - lo), -1.0), 1.0)
    if n == 2:
        c0, c1 = coef[0], coef[1]
    else:
        x2 = 2.0 * x
        c0, c1 = coef[n - 2], coef[n - 1]
        for i in range(3, n + 1):
            tmp = c0
            c0 = coef[n - i] - c1
            c1 = tmp + c1 * x2
    return c0 + c1 * x


@njit(cache=True)
def _pair_series(cos_w, k1, k2, lo, hi, coef):
    """:func:`pair_series1` at each of ``cos_w`` (flat)."""
    out = np.empty(cos_w.size)
    for m in range(cos_w.size):
        out[m] = pair_series1(cos_w[m], k1, k2, lo, hi, coef)
    return out


def pair_table(k1: float, k2: float):
    """The cached ``(lo, hi, coefficients)`` of log c(k1 P + k2 Q) in r (see
    :func:`pair_log_normaliser`), or None where only the quadrature is accurate enough."""
    key = (float(k1), float(k2))
    if key not in _PAIR_TABLES:
        _PAIR_TABLES[key] = _pair_table(*key)
    return _PAIR_TABLES[key]


def pair_log_normaliser(k1: float, k2: float, cos_w) -> np.ndarray:
    """:func:`mf_log_normaliser_pair` for an array of ``cos_w``, through a Chebyshev
    interpolant in r built once per (k1, k2) from the quadrature and checked against it to
    1e-12 (absolute) on a dense grid; the quadrature itself where no interpolant reaches
    that (concentrations in the hundreds and above)."""
    key = (float(k1), float(k2))
    table = pair_table(*key)
    cw = np.clip(np.asarray(cos_w, dtype=float), -1.0, 1.0)
    if table is None:
        flat = np.ascontiguousarray(cw.ravel())
        return mf_log_normaliser_pairs(key[0], key[1], flat).reshape(cw.shape)
    lo, hi, coef = table
    if coef.size == 1:
        return np.full(cw.shape, coef[0])
    return _pair_series(np.ascontiguousarray(cw.ravel()), key[0], key[1], float(lo),
                        float(hi), coef).reshape(cw.shape)


@njit(cache=True)
def mf_log_normaliser_many(F):
    """``log c`` of each parameter in F (n, 3, 3): (n,)."""
    out = np.empty(F.shape[0])
    for n in range(F.shape[0]):
        out[n] = mf_log_normaliser(F[n])
    return out


@njit(cache=True)
def bingham_coefficients(s):
    """The quaternion form's coefficients: ``tr(diag(s) R(q)) = sum_j c[j] q[j]^2`` for the
    unit quaternion ``q = (w, x, y, z)``."""
    c = np.empty(4)
    c[0] = s[0] + s[1] + s[2]
    c[1] = s[0] - s[1] - s[2]
    c[2] = -s[0] + s[1] - s[2]
    c[3] = -s[0] - s[1] + s[2]
    return c


@njit(cache=True)
def quaternion_to_rotation(q):
    """The rotation matrix of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


@njit(cache=True)
def _envelope_b(lam):
    """The envelope's b in [1, 4]: the root of ``h(b) = sum_j 1 / (b + 2 lam_j) - 1`` (Kent
    et al. 2013, q = 4; one lam_j is 0, so h(1) >= 0 >= h(4)), by Newton's method from
    b = 1: h is convex and decreasing, so the iterates rise to the root without passing
    it. (Any b in (0, 4] gives an exact sampler; this one accepts most often.)"""
    b = 1.0
    for _ in range(100):
        v = -1.0
        d = 0.0
        for j in range(4):
            t = 1.0 / (b + 2.0 * lam[j])
            v += t
            d += t * t
        step = v / d
        b += step
        if step <= 1e-15 * b:
            break
    return min(b, 4.0)


@njit(cache=True)
def _bingham_draw(rng, c):
    """A unit quaternion with density proportional to ``exp(sum_j c_j q_j^2)`` on S^3.

    With ``lam = max(c) - c >= 0`` the target is ``exp(-t)``, ``t = sum lam_j q_j^2``; the
    angular central Gaussian with ``Omega = I + 2 diag(lam) / b`` has density proportional
    to ``(q^T Omega q)^-2 = (1 + 2 t / b)^-2``, and ``exp(-t) (1 + 2 t / b)^2`` is at most
    ``exp(-(4 - b) / 2) (4 / b)^2`` (its maximum, at t = (4 - b) / 2), which bounds the ratio.
    """
    rng = as_generator(rng)
    top = max(max(c[0], c[1]), max(c[2], c[3]))
    lam = np.empty(4)
    for j in range(4):
        lam[j] = top - c[j]
    b = _envelope_b(lam)
    log_m = -0.5 * (4.0 - b) + 2.0 * math.log(4.0 / b)
    q = np.empty(4)
    while True:
        norm2 = 0.0
        for j in range(4):
            q[j] = rng.standard_normal() / math.sqrt(1.0 + 2.0 * lam[j] / b)
            norm2 += q[j] * q[j]
        norm = math.sqrt(norm2)
        t = 0.0
        for j in range(4):
            q[j] /= norm
            t += lam[j] * q[j] * q[j]
        log_ratio = -t + 2.0 * math.log1p(2.0 * t / b) - log_m
        if math.log(rng.random()) <= log_ratio:
            return q


@njit(cache=True)
def _mul(A, B, ta, tb):
    """The 3 x 3 product ``op(A) op(B)``, op the transpose where ``ta`` / ``tb`` (plain
    loops: BLAS's call costs more than the product at this size)."""
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += (A[k, i] if ta else A[i, k]) * (B[j, k] if tb else B[k, j])
            C[i, j] = t
    return C


@njit(cache=True)
def mf_draw(rng, F):
    """One rotation from MF(F)."""
    rng = as_generator(rng)
    U, s, V = proper_svd(np.ascontiguousarray(F))
    q = _bingham_draw(rng, bingham_coefficients(s))
    return _mul(_mul(U, quaternion_to_rotation(q), False, False), V, False, True)


@njit(cache=True)
def mf_draw_logpdf(rng, F, has_target, target):
    """One rotation from MF(F) (or ``target`` when ``has_target``) and its log density
    ``tr(F^T R) - log c(F)``, with one decomposition of F."""
    rng = as_generator(rng)
    U, s, V = proper_svd(np.ascontiguousarray(F))
    if has_target:
        R = target.copy()
    else:
        q = _bingham_draw(rng, bingham_coefficients(s))
        R = _mul(_mul(U, quaternion_to_rotation(q), False, False), V, False, True)
    t = 0.0
    for a in range(3):
        for b in range(3):
            t += F[a, b] * R[a, b]
    return R, t - mf_log_normaliser_s(s[0], s[1], s[2])


@njit(cache=True)
def mf_draw_scaled(rng, k, Q):
    """One rotation from MF(k Q) for a rotation Q and k >= 0 (U = Q, V = I, s = (k, k, k))."""
    rng = as_generator(rng)
    s = np.array([k, k, k])
    return _mul(Q, quaternion_to_rotation(_bingham_draw(rng, bingham_coefficients(s))), False,
                False)


@njit(cache=True)
def mf_draw_pair(rng, k1, P, k2, Q):
    """One rotation from MF(k1 P + k2 Q) for rotations P, Q and k1, k2 >= 0."""
    rng = as_generator(rng)
    F = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            F[i, j] = k1 * P[i, j] + k2 * Q[i, j]
    return mf_draw(rng, F)


@njit(cache=True)
def _mf_fill(rng, F, out):
    rng = as_generator(rng)
    for n in range(F.shape[0]):
        out[n] = mf_draw(rng, F[n])


def _check_parameter(F) -> np.ndarray:
    F = np.asarray(F, dtype=float)
    if F.ndim < 2 or F.shape[-2:] != (3, 3):
        raise ValueError(f"a matrix Fisher parameter is 3 x 3, got shape {F.shape}")
    if not np.all(np.isfinite(F)):
        raise ValueError("a matrix Fisher parameter must be finite")
    return F


def matrix_fisher_sample(F, rng: np.random.Generator, size=None) -> np.ndarray:
    """Rotations from MF(F), F of shape (..., 3, 3) (broadcast with ``size``): an array of
    shape (..., 3, 3), drawn in index order from ``rng``."""
    F = _check_parameter(F)
    shape = F.shape[:-2] if size is None else tuple(np.atleast_1d(size))
    flat = np.ascontiguousarray(np.broadcast_to(F, shape + (3, 3)).reshape(-1, 3, 3))
    out = np.empty_like(flat)
    _mf_fill(handle(rng), flat, out)
    return out.reshape(shape + (3, 3))


def matrix_fisher_logpdf(R, F) -> np.ndarray:
    """``tr(F^T R) - log c(F)``, the log density with respect to the Haar probability
    measure, broadcast over leading axes."""
    F = _check_parameter(F)
    R = np.asarray(R, dtype=float)
    logc = mf_log_normaliser_many(np.ascontiguousarray(F.reshape(-1, 3, 3))).reshape(F.shape[:-2])
    return np.einsum("...ab,...ab->...", F, R) - logc


def rotation_angle(R) -> np.ndarray:
    """The angle of each rotation (..., 3, 3), in [0, pi]."""
    tr = np.einsum("...aa->...", np.asarray(R, dtype=float))
    return np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))
