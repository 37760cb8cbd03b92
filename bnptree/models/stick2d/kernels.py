"""Compiled kernels of the stick model's hot loops (numba). Each takes arrays and scalars
and draws from the caller's ``numpy.random.Generator``, in the same order as the numpy
function it replaces, which stays as its test oracle:

- :func:`woodbury_table`, :func:`woodbury_blocks` and :func:`woodbury_paired` for the
  y-integrated likelihood tables of :mod:`.likelihood` (docs/model.md section 3);
- :func:`log_lik_markers` and :func:`log_base_nodes` for the log joint's data and base
  terms (:func:`.likelihood.log_lik_data`, :func:`.base.log_base`);
- :func:`theta_chain` for :func:`.base.sample_theta_chain` (eqs. 4-5, docs/model.md section 2);
- :func:`align_nodes` for :func:`.fits.align_rotations` (the launch refinement);
- :func:`rotations` for :func:`.updates.update_theta` (the Rotations move, exact g);
- :func:`scan_nodes` for the numpy body of :func:`.scan.param_scan` (docs/model.md section 6):
  per node, y's conditional means, theta with T integrated out, T from its y-marginal
  Gaussian, the Gamma and Laplace proposals of the precisions and s_T's exact conditional.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...core.bessel_series import sum_log_i0
from ...core.mask_patterns import mask_patterns
from ...core.mvn_kernels import mvn_draw, mvn_draw_lowrank
from ...core.rng_handle import as_generator
from ...core.special import LOG_2PI, gamma_logpdf1, log_i0_1, normal_logpdf1, vonmises_logpdf1
from ...core.vonmises import vonmises_draw, wrap

__all__ = ["align_nodes", "base_draws", "children_along_axis", "children_off_end", "gamma_step",
           "laplace_log_length", "log_base_nodes", "log_length_step", "log_lik_markers",
           "rotations", "scan_nodes", "stick_length", "theta_chain", "woodbury_blocks",
           "woodbury_paired", "woodbury_table"]

@njit(cache=True)
def theta_chain(theta_rows, rows, kappa_rho, kappa_nd, rng):
    """theta_k1 ~ vM(theta_rho1, kappa_rho), then frame by frame the normalised product of
    eq. (5), for B nodes whose parents' angles are ``theta_rows[rows[b]]`` (each parent's
    cosines and sines computed once); frames outer, nodes inner."""
    rng = as_generator(rng)
    B = rows.size
    F = theta_rows.shape[1]
    cos_p = np.empty(theta_rows.shape)
    sin_p = np.empty(theta_rows.shape)
    for r in range(theta_rows.shape[0]):
        for f in range(F):
            cos_p[r, f] = kappa_rho * math.cos(theta_rows[r, f])
            sin_p[r, f] = kappa_rho * math.sin(theta_rows[r, f])
    th = np.empty((B, F))
    for b in range(B):
        th[b, 0] = wrap(vonmises_draw(rng, kappa_rho) + theta_rows[rows[b], 0])
    for f in range(1, F):
        for b in range(B):
            c = kappa_nd * math.cos(th[b, f - 1]) + cos_p[rows[b], f]
            s = kappa_nd * math.sin(th[b, f - 1]) + sin_p[rows[b], f]
            th[b, f] = wrap(vonmises_draw(rng, math.hypot(c, s)) + math.atan2(s, c))
    return th


@njit(cache=True)
def base_draws(theta, T, s_yh, s_T, rows, a_sx, a_syh, a_syv, a_sT, scale_sx, scale_syh,
               scale_syv, scale_sT, kappa_rho, kappa_nd, rng):
    """One child's parameters under each node in ``rows`` (:func:`.base.sample_base`, the
    same draws in its order): the four precisions, each ``Gamma(a, 1 / scale)`` for every
    child in turn, then the joints ``T_rho + R L_rho + z / sqrt(s_rho,T)`` (z in C order
    over child, frame, axis), then the angle chains (:func:`theta_chain`)."""
    rng = as_generator(rng)
    B = rows.size
    F = theta.shape[1]
    out = np.empty((4, B))
    shapes = (a_sx, a_syh, a_syv, a_sT)
    scales = (scale_sx, scale_syh, scale_syv, scale_sT)
    for j in range(4):
        for b in range(B):
            out[j, b] = rng.gamma(shapes[j], scales[j])
    Tn = np.empty((B, F, 2))
    for b in range(B):
        p = rows[b]
        L = stick_length(s_yh, p)
        sd = 1.0 / math.sqrt(s_T[p])
        for f in range(F):
            Tn[b, f, 0] = (T[p, f, 0] + L * math.cos(theta[p, f])) + sd * rng.standard_normal()
            Tn[b, f, 1] = (T[p, f, 1] + L * math.sin(theta[p, f])) + sd * rng.standard_normal()
    th = theta_chain(theta, rows, kappa_rho, kappa_nd, rng)
    return out[0], out[1], out[2], out[3], Tn, th


@njit(cache=True)
def laplace_log_length(c, C, sy, sT, A, B, u0, max_iter):
    """Newton's method for the mode of ``c u - C e^u + 3 sy e^{u/2} + 6 s_T A e^{-u/2}
    - 18 s_T B e^{-u}`` from u0 (half-unit steps uphill where the curvature is not
    negative); returns ``(mode, sd)`` as :func:`.conditionals.s_yh_laplace`."""
    u = u0
    for _ in range(max_iter):
        eu, eh, emh, em = math.exp(u), math.exp(0.5 * u), math.exp(-0.5 * u), math.exp(-u)
        grad = c - C * eu + 1.5 * sy * eh - 3.0 * sT * A * emh + 18.0 * sT * B * em
        curv = -C * eu + 0.75 * sy * eh + 1.5 * sT * A * emh - 18.0 * sT * B * em
        if curv >= 0:
            step = math.copysign(0.5, grad)
        else:
            step = max(-1.0, min(1.0, -grad / curv))
        u += step
        if abs(step) < 1e-9:
            break
    eu, eh, emh, em = math.exp(u), math.exp(0.5 * u), math.exp(-0.5 * u), math.exp(-u)
    curv = -C * eu + 0.75 * sy * eh + 1.5 * sT * A * emh - 18.0 * sT * B * em
    return u, (1.0 / math.sqrt(-curv) if curv < 0 else 1.0)


@njit(cache=True)
def gamma_step(rng, has_target, value, shape, rate):
    """A Gamma(shape, rate) draw (``value`` when ``has_target``) and its log density: a
    scan's precision proposal."""
    rng = as_generator(rng)
    v = value if has_target else rng.gamma(shape, 1.0 / rate)
    return v, gamma_logpdf1(v, shape, rate)


@njit(cache=True)
def log_length_step(rng, has_target, value, c, C, sy, sT, A, B, u0):
    """s_yh = e^u with u from the Laplace approximation of :func:`laplace_log_length`
    (``value`` when ``has_target``) and the log density of s_yh."""
    rng = as_generator(rng)
    mode, sd = laplace_log_length(c, C, sy, sT, A, B, u0, 50)
    u = math.log(value) if has_target else mode + sd * rng.standard_normal()
    return math.exp(u), normal_logpdf1(u, mode, sd ** -2) - u


@njit(cache=True)
def stick_length(s_yh, k):
    """Node k's length ``6 / sqrt(s_yh,k)``, the root's 0 (:func:`.state.stick_lengths`)."""
    return 0.0 if k == 0 else 6.0 / math.sqrt(s_yh[k])


@njit(cache=True)
def children_along_axis(T, cos, sin, k, kids):
    """``A = sum_c sum_f (T_cf - T_kf) . e_kf`` over node k's children ``kids`` (e the
    stick's direction; :func:`.conditionals.s_yh_terms`); ``cos``, ``sin`` of theta."""
    A = 0.0
    for j in range(kids.size):
        for f in range(cos.shape[1]):
            A += ((T[kids[j], f, 0] - T[k, f, 0]) * cos[k, f]
                  + (T[kids[j], f, 1] - T[k, f, 1]) * sin[k, f])
    return A


@njit(cache=True)
def children_off_end(T, cos, sin, s_yh, k, kids):
    """``sum_c sum_f |T_cf - (R_kf L_k + T_kf)|^2`` over node k's children ``kids``: their
    joints' squared distances from k's end (s_T's conditional); ``cos``, ``sin`` of theta."""
    L_k = stick_length(s_yh, k)
    sq = 0.0
    for j in range(kids.size):
        for f in range(cos.shape[1]):
            d1 = T[kids[j], f, 0] - (T[k, f, 0] + L_k * cos[k, f])
            d2 = T[kids[j], f, 1] - (T[k, f, 1] + L_k * sin[k, f])
            sq += d1 * d1 + d2 * d2
    return sq


@njit(cache=True)
def _trig_row(theta, cos, sin, ready, k):
    if not ready[k]:
        for f in range(theta.shape[1]):
            cos[k, f] = math.cos(theta[k, f])
            sin[k, f] = math.sin(theta[k, f])
        ready[k] = True


@njit(cache=True)
def trig_family(theta, cos, sin, ready, node, rho, kids):
    """Fill the rows of ``node``, its parent ``rho`` and its children ``kids`` in the tables
    ``cos``, ``sin`` of theta where they are not ``ready`` (a scan's lazily computed
    trigonometric table)."""
    _trig_row(theta, cos, sin, ready, node)
    _trig_row(theta, cos, sin, ready, rho)
    for k in kids:
        _trig_row(theta, cos, sin, ready, k)


@njit(cache=True)
def trig(theta):
    """``(cos theta, sin theta)`` elementwise (the sticks' rotations, computed once for the
    loops over markers and frames that use them)."""
    flat = np.ascontiguousarray(theta).reshape(-1)
    c = np.empty(flat.size)
    s = np.empty(flat.size)
    for j in range(flat.size):
        c[j] = math.cos(flat[j])
        s[j] = math.sin(flat[j])
    return c.reshape(theta.shape), s.reshape(theta.shape)


@njit(cache=True)
def _residual_sums(X, M, i, cos, sin, T, k, y1, y2):
    """``(sum_f m_if |x_if - R(theta_kf) y - T_kf|^2, sum_f m_if)`` for marker i at node k
    with local position y = (y1, y2); ``cos``, ``sin`` (F,) of theta_k."""
    sq = 0.0
    w = 0.0
    for f in range(M.shape[1]):
        m = M[i, f]
        if m != 0.0:
            c, s = cos[f], sin[f]
            r1 = X[i, f, 0] - (c * y1 - s * y2) - T[k, f, 0]
            r2 = X[i, f, 1] - (s * y1 + c * y2) - T[k, f, 1]
            sq += m * (r1 * r1 + r2 * r2)
            w += m
    return sq, w


@njit(cache=True)
def _y_conditional(X, M, Fi, cos, sin, T, s_x, s_yh, s_yv, k, members, mean, sd):
    """Mean and sd (n, 2) of y_i | x_i, phi_k for the markers ``members`` of node k;
    ``cos``, ``sin`` (F,) of theta_k."""
    sx, py, pv = s_x[k], s_yh[k], s_yv[k]
    F = cos.size
    prior1 = 3.0 / math.sqrt(py)
    for n in range(members.size):
        i = members[n]
        w1 = 0.0
        w2 = 0.0
        for f in range(F):
            if M[i, f] != 0.0:
                c, s = cos[f], sin[f]
                d1, d2 = X[i, f, 0] - T[k, f, 0], X[i, f, 1] - T[k, f, 1]
                w1 += M[i, f] * (c * d1 + s * d2)
                w2 += M[i, f] * (-s * d1 + c * d2)
        P1 = py + sx * Fi[i]
        P2 = pv + sx * Fi[i]
        mean[n, 0] = (py * prior1 + sx * w1) / P1
        mean[n, 1] = (sx * w2) / P2
        sd[n, 0] = 1.0 / math.sqrt(P1)
        sd[n, 1] = 1.0 / math.sqrt(P2)


@njit(cache=True)
def _theta_terms(X, M, parents, cos, sin, T, s_x, s_yh, s_T, y, k, members, kids, a, b):
    """(a, b) (F,) of the von Mises in theta_kf with T_kf integrated out, y fixed
    (:func:`.scan.theta_T_marginal_terms`); ``cos``, ``sin`` of theta (the parent's row)."""
    F = cos.shape[1]
    rho = parents[k]
    L_rho, L_k = stick_length(s_yh, rho), stick_length(s_yh, k)
    sx, sT, s_rho = s_x[k], s_T[k], s_T[rho]
    nk = kids.size
    for f in range(F):
        e1 = L_rho * cos[rho, f] + T[rho, f, 0]
        e2 = L_rho * sin[rho, f] + T[rho, f, 1]
        n_f = 0.0
        xs1 = 0.0
        xs2 = 0.0
        B1 = 0.0
        B2 = 0.0
        dot_xy = 0.0
        cross_xy = 0.0
        for n in range(members.size):
            i = members[n]
            m = M[i, f]
            if m != 0.0:
                x1, x2 = X[i, f, 0] * m, X[i, f, 1] * m
                n_f += m
                xs1 += x1
                xs2 += x2
                B1 += m * y[i, 0]
                B2 += m * y[i, 1]
                dot_xy += x1 * y[i, 0] + x2 * y[i, 1]
                cross_xy += x2 * y[i, 0] - x1 * y[i, 1]
        tc1 = 0.0
        tc2 = 0.0
        for j in range(nk):
            tc1 += T[kids[j], f, 0]
            tc2 += T[kids[j], f, 1]
        P = sx * n_f + s_rho + nk * sT
        A01 = sx * xs1 + s_rho * e1 + sT * tc1
        A02 = sx * xs2 + s_rho * e2 + sT * tc2
        Bv1 = sx * B1 + nk * sT * L_k
        Bv2 = sx * B2
        a[f] = sx * dot_xy + sT * tc1 * L_k - (A01 * Bv1 + A02 * Bv2) / P
        b[f] = sx * cross_xy + sT * tc2 * L_k - (A02 * Bv1 - A01 * Bv2) / P


@njit(cache=True)
def _T_factors(X, M, Fi, parents, cos_t, sin_t, T, s_x, s_yh, s_yv, s_T, k, members,
               kids):
    """``(h, D, W)`` of T_k's y-marginal Gaussian, precision ``diag(D) - W W^T``, W with
    two columns per group of members that share a mask row
    (:func:`.scan.T_marginal_factors`); ``cos_t``, ``sin_t`` of theta (rows k and its
    parent's)."""
    F = cos_t.shape[1]
    cos, sin = cos_t[k], sin_t[k]
    n2 = 2 * F
    rho = parents[k]
    L_rho, L_k = stick_length(s_yh, rho), stick_length(s_yh, k)
    s_rho, sT, sx = s_T[rho], s_T[k], s_x[k]
    nk = kids.size
    n = members.size
    D = np.empty(n2)
    h = np.empty(n2)
    for f in range(F):
        h[2 * f] = s_rho * (L_rho * cos_t[rho, f] + T[rho, f, 0])
        h[2 * f + 1] = s_rho * (L_rho * sin_t[rho, f] + T[rho, f, 1])
        for j in range(nk):
            h[2 * f] += sT * (T[kids[j], f, 0] - L_k * cos[f])
            h[2 * f + 1] += sT * (T[kids[j], f, 1] - L_k * sin[f])
        D[2 * f] = s_rho + nk * sT
        D[2 * f + 1] = s_rho + nk * sT
    group, first = mask_patterns(M, members)
    q0 = np.zeros(first.size)
    q1 = np.zeros(first.size)
    half = 0.5 * L_k
    for a in range(n):
        i = members[a]
        c0 = sx * sx / (s_yh[k] + sx * Fi[i])  # s_x^2 C_n0
        c1 = sx * sx / (s_yv[k] + sx * Fi[i])
        q0[group[a]] += c0
        q1[group[a]] += c1
        u0 = 0.0
        u1 = 0.0
        for f in range(F):
            m = M[i, f]
            if m == 0.0:
                continue
            D[2 * f] += sx * m
            D[2 * f + 1] += sx * m
            r1 = (X[i, f, 0] - half * cos[f]) * m
            r2 = (X[i, f, 1] - half * sin[f]) * m
            u0 += cos[f] * r1 + sin[f] * r2
            u1 += -sin[f] * r1 + cos[f] * r2
            h[2 * f] += sx * r1
            h[2 * f + 1] += sx * r2
        g0, g1 = c0 * u0, c1 * u1
        for f in range(F):
            m = M[i, f]
            if m != 0.0:
                h[2 * f] -= m * (cos[f] * g0 - sin[f] * g1)
                h[2 * f + 1] -= m * (sin[f] * g0 + cos[f] * g1)
    # columns (p, 0) and (p, 1): R_f[:, 0] = (cos, sin), R_f[:, 1] = (-sin, cos)
    W = np.zeros((n2, 2 * first.size))
    for p in range(first.size):
        w0, w1 = math.sqrt(q0[p]), math.sqrt(q1[p])
        for f in range(F):
            m = M[first[p], f]
            W[2 * f, 2 * p] = w0 * m * cos[f]
            W[2 * f + 1, 2 * p] = w0 * m * sin[f]
            W[2 * f, 2 * p + 1] = -w1 * m * sin[f]
            W[2 * f + 1, 2 * p + 1] = w1 * m * cos[f]
    return h, D, W


@njit(cache=True)
def scan_nodes(X, M, Fi, parents, indicators, theta, T, s_x, s_yh, s_yv, s_T, y, nodes,
               kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T,
               b_sx, b_syh, b_syv, b_sT, b_0T, rng, has_target, t_theta, t_T, t_s_x,
               t_s_yh, t_s_yv, t_s_T):
    """One parameter scan of ``nodes`` in order (:func:`.scan.param_scan`), changing the
    state arrays in place; returns log q. With ``has_target`` the ``t_*`` arrays are the
    target's values, taken instead of drawn."""
    rng = as_generator(rng)
    F = theta.shape[1]
    logq = 0.0
    a = np.empty(F)
    b = np.empty(F)
    cos = np.empty(theta.shape)  # rows filled as needed, kept in step with theta
    sin = np.empty(theta.shape)
    ready = np.zeros(theta.shape[0], dtype=np.bool_)
    for node in nodes:
        members = np.flatnonzero(indicators == node)
        kids = np.flatnonzero(parents == node)
        rho = parents[node]
        trig_family(theta, cos, sin, ready, node, rho, kids)
        ck, sk = cos[node], sin[node]
        n = members.size
        ym = np.empty((n, 2))
        ysd = np.empty((n, 2))
        if n:
            _y_conditional(X, M, Fi, ck, sk, T, s_x, s_yh, s_yv, node, members, ym, ysd)
            for j in range(n):
                y[members[j], 0] = ym[j, 0]
                y[members[j], 1] = ym[j, 1]
        _theta_terms(X, M, parents, cos, sin, T, s_x, s_yh, s_T, y, node, members, kids, a,
                     b)
        for fpar in range(2):
            for f in range(fpar, F, 2):
                a1, b1 = _prior_terms_cs(cos, sin, node, f, rho, kids, kids.size, kappa_rho,
                                         kappa_nd)
                aa, bb = a[f] + a1, b[f] + b1
                mu, kap = math.atan2(bb, aa), math.hypot(aa, bb)
                if has_target:
                    th = t_theta[node, f]
                else:
                    th = wrap(vonmises_draw(rng, kap) + mu)
                logq += vonmises_logpdf1(th, mu, kap)
                theta[node, f] = th
                ck[f], sk[f] = math.cos(th), math.sin(th)
        # T given theta, y integrated out
        hT, D, W = _T_factors(X, M, Fi, parents, cos, sin, T, s_x, s_yh, s_yv, s_T,
                              node, members, kids)
        if W.shape[1] < W.shape[0]:  # rank below 2F: Woodbury
            Tk, lq = mvn_draw_lowrank(hT, D, W, rng, has_target, t_T[node].ravel())
        else:
            Lam = -np.dot(W, W.T.copy())
            for j in range(2 * F):
                Lam[j, j] += D[j]
            Tk, lq = mvn_draw(hT, Lam, rng, has_target, t_T[node].ravel())
        logq += lq
        for f in range(F):
            T[node, f, 0] = Tk[2 * f]
            T[node, f, 1] = Tk[2 * f + 1]
        # precisions: Gamma proposals with the expected statistics under y | x, phi
        _y_conditional(X, M, Fi, ck, sk, T, s_x, s_yh, s_yv, node, members, ym, ysd)
        ss_x = 0.0
        n_obs = 0.0
        ss_v = 0.0
        sy = 0.0
        syy = 0.0
        for j in range(n):
            i = members[j]
            sq, w = _residual_sums(X, M, i, ck, sk, T, node, ym[j, 0], ym[j, 1])
            ss_x += sq + w * (ysd[j, 0] ** 2 + ysd[j, 1] ** 2)
            n_obs += Fi[i]
            ss_v += ym[j, 1] ** 2 + ysd[j, 1] ** 2
            sy += ym[j, 0]
            syy += ym[j, 0] ** 2 + ysd[j, 0] ** 2
        s_x[node], lq = gamma_step(rng, has_target, t_s_x[node], a_sx + n_obs,
                                   b_sx + 0.5 * ss_x)
        logq += lq
        s_yv[node], lq = gamma_step(rng, has_target, t_s_yv[node], a_syv + 0.5 * n,
                                    b_syv + 0.5 * ss_v)
        logq += lq
        # s_yh (the length): Laplace in log s_yh with the expected y statistics
        A = children_along_axis(T, cos, sin, node, kids)
        B = float(kids.size * F)
        s_yh[node], lq = log_length_step(rng, has_target, t_s_yh[node], a_syh + 0.5 * n,
                                         b_syh + 0.5 * syy, sy, s_T[node], A, B,
                                         math.log(s_yh[node]))
        logq += lq
        # s_T from its exact conditional, given the length just drawn
        sq = children_off_end(T, cos, sin, s_yh, node, kids)
        a_T, b_T = (a_0T, b_0T) if node == 0 else (a_sT, b_sT)
        s_T[node], lq = gamma_step(rng, has_target, t_s_T[node], a_T + kids.size * F,
                                   b_T + 0.5 * sq)
        logq += lq
    return logq


COARSE = 4  # the launch alignment's coarse grid: every 4th point of its turns


@njit(cache=True)
def _align_score(d, a_terms, b_terms, a1, b1, y0, n, F, half, s_yh, s_yv, kappa):
    """The launch alignment's score of the turn d (:func:`align_nodes`); ``kappa`` (F,)
    work space."""
    c, s = math.cos(d), math.sin(d)
    for f in range(F):
        aa = a_terms[2, f] + a1[f] + c * (a_terms[0, f] - a_terms[2, f]) + s * (
            a_terms[1, f] - a_terms[2, f])
        bb = b_terms[2, f] + b1[f] + c * (b_terms[0, f] - b_terms[2, f]) + s * (
            b_terms[1, f] - b_terms[2, f])
        kappa[f] = math.hypot(aa, bb)
    score = sum_log_i0(kappa)
    for j in range(n):
        y1 = c * y0[j, 0] + s * y0[j, 1]
        y2 = c * y0[j, 1] - s * y0[j, 0]
        score -= 0.5 * s_yh * (y1 - half) ** 2 + 0.5 * s_yv * y2 * y2
    return score


@njit(cache=True)
def align_nodes(X, M, Fi, parents, indicators, theta, T, s_x, s_yh, s_yv, s_T, y, nodes,
                kappa_rho, kappa_nd, d):
    """:func:`.fits.align_rotations` on the state arrays (theta and y changed in place):
    for each node, the common turn d (a grid) that maximises the y prior plus theta's
    von Mises log normalisers with T integrated out, and theta at that von Mises' mean."""
    F = theta.shape[1]
    G = d.size
    work = y.copy()
    a_terms = np.empty((3, F))
    b_terms = np.empty((3, F))
    kappa = np.empty(F)
    cos = np.empty(theta.shape)  # rows filled as needed, kept in step with theta
    sin = np.empty(theta.shape)
    ready = np.zeros(theta.shape[0], dtype=np.bool_)
    for node in nodes:
        members = np.flatnonzero(indicators == node)
        n = members.size
        if n == 0:
            continue
        kids = np.flatnonzero(parents == node)
        rho = parents[node]
        trig_family(theta, cos, sin, ready, node, rho, kids)
        y0 = np.empty((n, 2))
        sd = np.empty((n, 2))
        ck, sk = cos[node], sin[node]
        _y_conditional(X, M, Fi, ck, sk, T, s_x, s_yh, s_yv, node, members, y0, sd)
        # theta's (a, b) are affine in y: their values at y0, at (y2, -y1) and at 0
        for basis in range(3):
            for j in range(n):
                i = members[j]
                if basis == 0:
                    work[i, 0], work[i, 1] = y0[j, 0], y0[j, 1]
                elif basis == 1:
                    work[i, 0], work[i, 1] = y0[j, 1], -y0[j, 0]
                else:
                    work[i, 0], work[i, 1] = 0.0, 0.0
            _theta_terms(X, M, parents, cos, sin, T, s_x, s_yh, s_T, work, node, members, kids,
                         a_terms[basis], b_terms[basis])
        a1 = np.empty(F)
        b1 = np.empty(F)
        for f in range(F):
            a1[f], b1[f] = _prior_terms_cs(cos, sin, node, f, rho, kids, kids.size, kappa_rho,
                                           kappa_nd)
        half = 3.0 / math.sqrt(s_yh[node])
        # every COARSE-th grid point, then the points around the best of them; the best of
        # those evaluated, the first on ties (the grid's argmax where the score is unimodal
        # on the coarse grid's scale)
        scores = np.full(G, -math.inf)
        done = np.zeros(G, dtype=np.bool_)
        g_coarse, best = 0, -math.inf
        for g in range(G):
            if g % COARSE == 0 or g == G - 1:
                scores[g] = _align_score(d[g], a_terms, b_terms, a1, b1, y0, n, F, half,
                                         s_yh[node], s_yv[node], kappa)
                done[g] = True
                if scores[g] > best:
                    best, g_coarse = scores[g], g
        for g in range(max(g_coarse - COARSE + 1, 0), min(g_coarse + COARSE, G)):
            if not done[g]:
                scores[g] = _align_score(d[g], a_terms, b_terms, a1, b1, y0, n, F, half,
                                         s_yh[node], s_yv[node], kappa)
                done[g] = True
        best, g_best = -math.inf, 0
        for g in range(G):
            if done[g] and scores[g] > best:
                best, g_best = scores[g], g
        c, s = math.cos(d[g_best]), math.sin(d[g_best])
        for f in range(F):
            aa = a_terms[2, f] + a1[f] + c * (a_terms[0, f] - a_terms[2, f]) + s * (
                a_terms[1, f] - a_terms[2, f])
            bb = b_terms[2, f] + b1[f] + c * (b_terms[0, f] - b_terms[2, f]) + s * (
                b_terms[1, f] - b_terms[2, f])
            theta[node, f] = math.atan2(bb, aa)
        ready[node] = False  # turned: its row is recomputed if a later node reads it
        for j in range(n):
            i = members[j]
            y1 = c * y0[j, 0] + s * y0[j, 1]
            y2 = c * y0[j, 1] - s * y0[j, 0]
            y[i, 0], y[i, 1] = y1, y2
            work[i, 0], work[i, 1] = y1, y2


@njit(cache=True)
def _correction(cos, sin, parents, kids_of, n_kids, k, f, kappa_rho, kappa_nd):
    """g(theta_kf) of docs/model.md section 4 (:func:`.conditionals.theta_correction`) from
    the angles' ``cos`` and ``sin``."""
    F = cos.shape[1]
    g = 0.0
    if f < F - 1:
        rho = parents[k]
        g -= log_i0_1(math.hypot(kappa_nd * cos[k, f] + kappa_rho * cos[rho, f + 1],
                                 kappa_nd * sin[k, f] + kappa_rho * sin[rho, f + 1]))
    if f > 0:
        for j in range(n_kids[k]):
            c = kids_of[k, j]
            g -= log_i0_1(math.hypot(kappa_nd * cos[c, f - 1] + kappa_rho * cos[k, f],
                                     kappa_nd * sin[c, f - 1] + kappa_rho * sin[k, f]))
    return g


@njit(cache=True)
def _prior_terms_cs(cos, sin, k, f, rho, kids, n_kids, kappa_rho, kappa_nd):
    """The von Mises neighbour parts (a, b) of eq. (20)-(21) at node k, frame f, from the
    angles' ``cos`` and ``sin``: its parent's and its ``n_kids`` children's angles
    (``kids[:n_kids]``) and its own neighbouring frames
    (:func:`.scan.theta_prior_terms_node`)."""
    F = cos.shape[1]
    a = kappa_rho * cos[rho, f]
    b = kappa_rho * sin[rho, f]
    for j in range(n_kids):
        a += kappa_rho * cos[kids[j], f]
        b += kappa_rho * sin[kids[j], f]
    if f > 0:
        a += kappa_nd * cos[k, f - 1]
        b += kappa_nd * sin[k, f - 1]
    if f < F - 1:
        a += kappa_nd * cos[k, f + 1]
        b += kappa_nd * sin[k, f + 1]
    return a, b


@njit(cache=True)
def rotations(X, M, parents, indicators, depth, theta, T, s_x, s_yh, s_T, y, kappa_rho,
              kappa_nd, rng):
    """The Rotations move (:func:`.updates.update_theta` with the exact g): four blocks
    (depth parity x frame parity) of von Mises proposals from eq. (19), each block's draws
    then its uniforms in row-major order, accepted with min(1, exp(g(new) - g(old))).
    Changes ``theta`` in place; returns (proposed, accepted)."""
    rng = as_generator(rng)
    K1, F = theta.shape
    I = indicators.size
    n_kids = np.zeros(K1, dtype=np.int64)
    for k in range(1, K1):
        n_kids[parents[k]] += 1
    kids_of = np.zeros((K1, max(1, n_kids.max())), dtype=np.int64)
    fill = np.zeros(K1, dtype=np.int64)
    for k in range(1, K1):
        p = parents[k]
        kids_of[p, fill[p]] = k
        fill[p] += 1
    # the angle-free parts of eq. (20)-(21): data and child joints
    a0 = np.zeros((K1, F))
    b0 = np.zeros((K1, F))
    for i in range(I):
        k = indicators[i]
        for f in range(F):
            m = M[i, f]
            if m != 0.0:
                d1 = m * (X[i, f, 0] - T[k, f, 0])
                d2 = m * (X[i, f, 1] - T[k, f, 1])
                a0[k, f] += s_x[k] * (y[i, 0] * d1 + y[i, 1] * d2)
                b0[k, f] += s_x[k] * (y[i, 0] * d2 - y[i, 1] * d1)
    for k in range(1, K1):
        w = s_T[k] * stick_length(s_yh, k)
        for j in range(n_kids[k]):
            c = kids_of[k, j]
            for f in range(F):
                a0[k, f] += w * (T[c, f, 0] - T[k, f, 0])
                b0[k, f] += w * (T[c, f, 1] - T[k, f, 1])
    n_prop = 0
    n_acc = 0
    prop = np.empty(K1 * F)
    cos, sin = trig(theta)  # kept in step with theta
    for dpar in (1, 0):
        for fpar in range(2):
            n = 0
            for k in range(1, K1):
                if depth[k] % 2 != dpar:
                    continue
                rho = parents[k]
                for f in range(fpar, F, 2):
                    a, b = _prior_terms_cs(cos, sin, k, f, rho, kids_of[k], n_kids[k],
                                           kappa_rho, kappa_nd)
                    a += a0[k, f]
                    b += b0[k, f]
                    prop[n] = wrap(vonmises_draw(rng, math.hypot(a, b)) + math.atan2(b, a))
                    n += 1
            n_prop += n
            n = 0
            for k in range(1, K1):
                if depth[k] % 2 != dpar:
                    continue
                for f in range(fpar, F, 2):
                    old_c, old_s = cos[k, f], sin[k, f]
                    g_old = _correction(cos, sin, parents, kids_of, n_kids, k, f, kappa_rho,
                                        kappa_nd)
                    cos[k, f], sin[k, f] = math.cos(prop[n]), math.sin(prop[n])
                    g_new = _correction(cos, sin, parents, kids_of, n_kids, k, f, kappa_rho,
                                        kappa_nd)
                    if math.log(rng.random()) < g_new - g_old:
                        n_acc += 1
                        theta[k, f] = prop[n]
                    else:
                        cos[k, f], sin[k, f] = old_c, old_s
                    n += 1
    return n_prop, n_acc


@njit(cache=True)
def _woodbury_combine1(Fi, sx, syh, syv, sumsq, u1, u2):
    sxF = sx * Fi
    return (Fi * (math.log(sx) - LOG_2PI)
            - 0.5 * (math.log1p(sxF / syh) + math.log1p(sxF / syv))
            - 0.5 * sx * sumsq
            + 0.5 * sx * sx * (u1 * u1 / (syh + sxF) + u2 * u2 / (syv + sxF)))


@njit(cache=True)
def _pair_sums(X, M, i, half, cos, sin, T):
    """The frame sums of docs/model.md section 3 for marker i under one parameter set
    (half-length, the angles' cos and sin (F,), joints T (F, 2)): ``(sum_f m |x - c|^2,
    u1 + F_i l/2, u2)`` with c the stick's centre and u = sum_f R^T (x - m T)."""
    sumsq = 0.0
    u1 = 0.0
    u2 = 0.0
    for f in range(M.shape[1]):
        m = M[i, f]
        if m == 0.0:
            continue
        x1, x2 = X[i, f, 0], X[i, f, 1]
        d1 = x1 - half * cos[f] - T[f, 0]
        d2 = x2 - half * sin[f] - T[f, 1]
        sumsq += m * (d1 * d1 + d2 * d2)
        t1 = x1 - m * T[f, 0]
        t2 = x2 - m * T[f, 1]
        u1 += cos[f] * t1 + sin[f] * t2
        u2 += -sin[f] * t1 + cos[f] * t2
    return sumsq, u1, u2


@njit(cache=True)
def woodbury_table(X, M, Fi, s_x, s_yh, s_yv, T, theta):
    """docs/model.md section 3's marginal log likelihood of every marker (rows of X) under
    every node-parameter set (B of them): (I, B) (:func:`.likelihood.woodbury_log_lik`)."""
    I, F = M.shape
    B = s_x.size
    out = np.empty((I, B))
    cos = np.empty(F)
    sin = np.empty(F)
    for b in range(B):
        half = 3.0 / math.sqrt(s_yh[b])
        for f in range(F):
            cos[f], sin[f] = math.cos(theta[b, f]), math.sin(theta[b, f])
        for i in range(I):
            sumsq, u1, u2 = _pair_sums(X, M, i, half, cos, sin, T[b])
            out[i, b] = _woodbury_combine1(Fi[i], s_x[b], s_yh[b], s_yv[b], sumsq,
                                           u1 - Fi[i] * half, u2)
    return out


@njit(cache=True)
def woodbury_rows(X, M, Fi, rows, s_x, s_yh, s_yv, T, theta, nodes):
    """:func:`woodbury_table` of the markers ``rows`` against the state's ``nodes`` (the
    same arithmetic, no copies): (rows, nodes)."""
    F = M.shape[1]
    out = np.empty((rows.size, nodes.size))
    cos = np.empty(F)
    sin = np.empty(F)
    for m in range(nodes.size):
        b = nodes[m]
        half = 3.0 / math.sqrt(s_yh[b])
        for f in range(F):
            cos[f], sin[f] = math.cos(theta[b, f]), math.sin(theta[b, f])
        for n in range(rows.size):
            i = rows[n]
            sumsq, u1, u2 = _pair_sums(X, M, i, half, cos, sin, T[b])
            out[n, m] = _woodbury_combine1(Fi[i], s_x[b], s_yh[b], s_yv[b], sumsq,
                                           u1 - Fi[i] * half, u2)
    return out


@njit(cache=True)
def woodbury_blocks(X, M, Fi, order, ends, s_x, s_yh, s_yv, T, theta):
    """:func:`woodbury_table` of block after block in one call: the markers
    ``order[ends[b]:ends[b + 1]]`` against parameter sets ``b W`` to ``(b + 1) W - 1`` (W the
    sets per block), rows in ``order``'s order: (order.size, W)."""
    F = M.shape[1]
    n_blocks = ends.size - 1
    W = s_x.size // n_blocks
    out = np.empty((order.size, W))
    cos = np.empty(F)
    sin = np.empty(F)
    for blk in range(n_blocks):
        for j in range(W):
            b = blk * W + j
            half = 3.0 / math.sqrt(s_yh[b])
            for f in range(F):
                cos[f], sin[f] = math.cos(theta[b, f]), math.sin(theta[b, f])
            for n in range(ends[blk], ends[blk + 1]):
                i = order[n]
                sumsq, u1, u2 = _pair_sums(X, M, i, half, cos, sin, T[b])
                out[n, j] = _woodbury_combine1(Fi[i], s_x[b], s_yh[b], s_yv[b], sumsq,
                                               u1 - Fi[i] * half, u2)
    return out


@njit(cache=True)
def woodbury_paired(X, M, Fi, s_x, s_yh, s_yv, T, theta):
    """As :func:`woodbury_table`, marker n against its own B parameter sets (the leading
    (n, B) axes of the parameters): (n, B) (:func:`.likelihood.woodbury_log_lik_paired`)."""
    I, F = M.shape
    B = s_x.shape[1]
    out = np.empty((I, B))
    cos = np.empty(F)
    sin = np.empty(F)
    for i in range(I):
        for b in range(B):
            half = 3.0 / math.sqrt(s_yh[i, b])
            for f in range(F):
                if M[i, f] != 0.0:
                    cos[f], sin[f] = math.cos(theta[i, b, f]), math.sin(theta[i, b, f])
            sumsq, u1, u2 = _pair_sums(X, M, i, half, cos, sin, T[i, b])
            out[i, b] = _woodbury_combine1(Fi[i], s_x[i, b], s_yh[i, b], s_yv[i, b], sumsq,
                                           u1 - Fi[i] * half, u2)
    return out


@njit(cache=True)
def log_lik_markers(X, M, Fi, indicators, theta, T, s_x, s_yh, s_yv, y):
    """Per marker log p(y_i | phi) + log p(x_i | y_i, phi) (:func:`.likelihood.log_lik_data`)."""
    I, F = M.shape
    out = np.empty(I)
    cos, sin = trig(theta)
    for i in range(I):
        k = indicators[i]
        half = 3.0 / math.sqrt(s_yh[k])
        ly = (0.5 * (math.log(s_yh[k]) + math.log(s_yv[k])) - LOG_2PI
              - 0.5 * s_yh[k] * (y[i, 0] - half) ** 2 - 0.5 * s_yv[k] * y[i, 1] ** 2)
        sq = _residual_sums(X, M, i, cos[k], sin[k], T, k, y[i, 0], y[i, 1])[0]
        out[i] = ly + Fi[i] * (math.log(s_x[k]) - LOG_2PI) - 0.5 * s_x[k] * sq
    return out


@njit(cache=True)
def log_base_nodes(parents, theta, T, s_x, s_yh, s_yv, s_T, nodes, a_sx, a_syh, a_syv, a_sT,
                   b_sx, b_syh, b_syv, b_sT, kappa_rho, kappa_nd):
    """log G(phi_k | phi_parent) for ``nodes`` (:func:`.base.log_base`): the precisions'
    Gammas, the joints around the parent's end and the angle chain (eqs. 3-5)."""
    F = theta.shape[1]
    out = np.empty(nodes.size)
    log_i0_rho = log_i0_1(kappa_rho)
    for n in range(nodes.size):
        k = nodes[n]
        p = parents[k]
        lp = (gamma_logpdf1(s_x[k], a_sx, b_sx) + gamma_logpdf1(s_yh[k], a_syh, b_syh)
              + gamma_logpdf1(s_yv[k], a_syv, b_syv) + gamma_logpdf1(s_T[k], a_sT, b_sT))
        L_p = stick_length(s_yh, p)
        sq = 0.0
        for f in range(F):
            e1 = T[p, f, 0] + L_p * math.cos(theta[p, f])
            e2 = T[p, f, 1] + L_p * math.sin(theta[p, f])
            d1, d2 = T[k, f, 0] - e1, T[k, f, 1] - e2
            sq += d1 * d1 + d2 * d2
        sT = s_T[p]
        lp += F * (math.log(sT) - LOG_2PI) - 0.5 * sT * sq
        lp += kappa_rho * math.cos(theta[k, 0] - theta[p, 0]) - LOG_2PI - log_i0_rho
        for f in range(1, F):
            prev, par, cur = theta[k, f - 1], theta[p, f], theta[k, f]
            c = kappa_nd * math.cos(prev) + kappa_rho * math.cos(par)
            s = kappa_nd * math.sin(prev) + kappa_rho * math.sin(par)
            lp += (kappa_nd * math.cos(cur - prev) + kappa_rho * math.cos(cur - par)
                   - LOG_2PI - log_i0_1(math.hypot(c, s)))
        out[n] = lp
    return out
