"""Compiled kernels of the stick model's fixed-tree parameter updates (docs/model.md
section 4), each beside the numpy function it replaces, which stays as its test oracle:

- :func:`T_conditional_nodes` for :func:`.conditionals.T_conditional`;
- :func:`y_conditional_markers` for :func:`.likelihood.y_conditional` over markers of any
  nodes (the LocalPositions move);
- :func:`residual_node_sums` for the data sums of :func:`.conditionals.s_x_conditional`;
- :func:`joint_node_sums` for the joint sums of :func:`.conditionals.s_T_conditional`;
- :func:`length_slice` for the LengthPrecisions move: a slice update of u = log s_yh of
  every stick (:func:`bnptree.core.distributions.slice_sample` on
  :func:`.conditionals.s_yh_log_conditional`), drawing in the same order;
- whole moves in one call, drawing what the numpy move draws in its order:
  :func:`translations_step` (Translations), :func:`noise_step` (NoisePrecisions),
  :func:`vertical_step` (VerticalPrecisions), :func:`joint_precision_step`
  (JointPrecisions).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...core.rng_handle import as_generator
from .kernels import (
    _residual_sums,
    _y_conditional,
    children_along_axis,
    children_off_end,
    stick_length,
    trig,
)

__all__ = ["T_conditional_nodes", "gamma_draws", "joint_node_sums", "joint_precision_step",
           "length_slice", "noise_step", "residual_node_sums", "translations_step",
           "vertical_step", "y_conditional_markers"]


@njit(cache=True)
def T_conditional_nodes(X, M, parents, indicators, theta, T, s_x, s_yh, s_T, y, nodes):
    """Mean (n, F, 2) and precision (n, F) of T_k | rest for ``nodes``, no node the parent
    of another: the parent's end, the node's data ``x_if - R_kf y_i`` and its children's
    joints ``T_cf - R_kf L_k``."""
    cos, sin = trig(theta)
    return _T_conditional(X, M, parents, indicators, cos, sin, T, s_x, s_yh, s_T, y, nodes)


@njit(cache=True)
def _T_conditional(X, M, parents, indicators, cos, sin, T, s_x, s_yh, s_T, y, nodes):
    """:func:`T_conditional_nodes` given the angles' ``cos`` and ``sin``."""
    I, F = M.shape
    n = nodes.size
    num = np.zeros((n, F, 2))
    prec = np.zeros((n, F))
    row = np.full(parents.size, -1)
    for j in range(n):
        row[nodes[j]] = j
    for i in range(I):  # the data
        j = row[indicators[i]]
        if j < 0:
            continue
        k = nodes[j]
        sx = s_x[k]
        for f in range(F):
            m = M[i, f]
            if m != 0.0:
                c, s = cos[k, f], sin[k, f]
                num[j, f, 0] += sx * m * (X[i, f, 0] - (c * y[i, 0] - s * y[i, 1]))
                num[j, f, 1] += sx * m * (X[i, f, 1] - (s * y[i, 0] + c * y[i, 1]))
                prec[j, f] += sx * m
    for c_ in range(1, parents.size):  # the children's joints
        j = row[parents[c_]]
        if j < 0:
            continue
        k = nodes[j]
        sk, Lk = s_T[k], stick_length(s_yh, k)
        for f in range(F):
            num[j, f, 0] += sk * (T[c_, f, 0] - Lk * cos[k, f])
            num[j, f, 1] += sk * (T[c_, f, 1] - Lk * sin[k, f])
            prec[j, f] += sk
    mean = np.empty((n, F, 2))
    for j in range(n):  # the parent's end
        k = nodes[j]
        p = parents[k]
        sp, Lp = s_T[p], stick_length(s_yh, p)
        for f in range(F):
            P = sp + prec[j, f]
            prec[j, f] = P
            mean[j, f, 0] = (sp * (T[p, f, 0] + Lp * cos[p, f]) + num[j, f, 0]) / P
            mean[j, f, 1] = (sp * (T[p, f, 1] + Lp * sin[p, f]) + num[j, f, 1]) / P
    return mean, prec


@njit(cache=True)
def y_conditional_markers(X, M, Fi, indicators, theta, T, s_x, s_yh, s_yv, markers):
    """Mean and sd (n, 2) of y_i | x_i, phi_{c_i} for ``markers``."""
    n = markers.size
    mean = np.empty((n, 2))
    sd = np.empty((n, 2))
    one = np.empty(1, dtype=np.int64)
    cos, sin = trig(theta)
    for j in range(n):
        one[0] = markers[j]
        k = indicators[markers[j]]
        _y_conditional(X, M, Fi, cos[k], sin[k], T, s_x, s_yh, s_yv, k, one,
                       mean[j:j + 1], sd[j:j + 1])
    return mean, sd


@njit(cache=True)
def residual_node_sums(X, M, indicators, theta, T, y, n_nodes):
    """``sum_i sum_f m_if |x_if - R_kf y_i - T_kf|^2`` over each node's markers (K+1,)."""
    out = np.zeros(n_nodes)
    cos, sin = trig(theta)
    for i in range(M.shape[0]):
        k = indicators[i]
        out[k] += _residual_sums(X, M, i, cos[k], sin[k], T, k, y[i, 0], y[i, 1])[0]
    return out


@njit(cache=True)
def joint_node_sums(parents, theta, T, s_yh):
    """``sum_c sum_f |T_cf - (R_kf L_k + T_kf)|^2`` over each node's children (K+1,)."""
    out = np.zeros(parents.size)
    cos, sin = trig(theta)
    for k in range(parents.size):
        out[k] = children_off_end(T, cos, sin, s_yh, k, np.flatnonzero(parents == k))
    return out


@njit(cache=True)
def _log_length(u, a, b, n, sy, syy, A, B, sT):
    """log p(u = log s_yh | rest) up to a constant (:func:`.conditionals.s_yh_log_conditional`)."""
    eu = math.exp(u)
    l = 6.0 * math.exp(-0.5 * u)
    return (a * u - b * eu + 0.5 * n * u - 0.5 * (eu * syy - 6.0 * math.exp(0.5 * u) * sy + 9.0 * n)
            + sT * (l * A - 0.5 * l * l * B))


@njit(cache=True)
def length_slice(parents, indicators, theta, T, s_T, y, s_yh, a_syh, b_syh, width, max_steps,
                 rng):
    """One slice update (stepping out, shrinkage; Neal 2003) of u = log s_yh,k for every
    stick k in order, in place on ``s_yh``; returns the number of density evaluations."""
    rng = as_generator(rng)
    K1, F = theta.shape
    n_eval = 0
    cos, sin = trig(theta)
    for k in range(1, K1):
        n = 0.0
        sy = 0.0
        syy = 0.0
        for i in range(indicators.size):
            if indicators[i] == k:
                n += 1.0
                sy += y[i, 0]
                syy += y[i, 0] * y[i, 0]
        kids = np.flatnonzero(parents == k)
        A = children_along_axis(T, cos, sin, k, kids)
        B = float(kids.size * F)
        sT = s_T[k]
        x0 = math.log(s_yh[k])
        f0 = _log_length(x0, a_syh, b_syh, n, sy, syy, A, B, sT)
        n_eval += 1
        if not math.isfinite(f0):
            raise ValueError("slice sampler started at a point of zero density")
        logy = f0 - rng.standard_exponential()
        left = x0 - width * rng.random()
        right = left + width
        j = int(math.floor(max_steps * rng.random()))
        m = max_steps - 1 - j
        while j > 0:
            n_eval += 1
            if not _log_length(left, a_syh, b_syh, n, sy, syy, A, B, sT) > logy:
                break
            left -= width
            j -= 1
        while m > 0:
            n_eval += 1
            if not _log_length(right, a_syh, b_syh, n, sy, syy, A, B, sT) > logy:
                break
            right += width
            m -= 1
        x1 = x0
        while True:
            x = left + (right - left) * rng.random()
            n_eval += 1
            if _log_length(x, a_syh, b_syh, n, sy, syy, A, B, sT) > logy:
                x1 = x
                break
            if x < x0:
                left = x
            else:
                right = x
            if right - left < 1e-14 * max(1.0, abs(x0)):
                break
        s_yh[k] = math.exp(x1)
    return n_eval


@njit(cache=True)
def translations_step(X, M, parents, indicators, depth, theta, T, s_x, s_yh, s_T, y, rng):
    """The Translations move in one call (:func:`.updates.update_T`): T_k | rest for the
    non-root nodes of depth parity 1, then of parity 0, each block from
    :func:`T_conditional_nodes` and drawn as ``mean + z / sqrt(prec)`` with z in C order
    over (node, frame, axis), the numpy move's draws; changes ``T`` in place."""
    rng = as_generator(rng)
    F = T.shape[1]
    cos, sin = trig(theta)
    for parity in (1, 0):
        nodes = np.flatnonzero((depth % 2 == parity) & (np.arange(parents.size) > 0))
        n = nodes.size
        if n == 0:
            continue
        mean, prec = _T_conditional(X, M, parents, indicators, cos, sin, T, s_x, s_yh, s_T,
                                    y, nodes)
        for j in range(n):
            for f in range(F):
                sd = math.sqrt(prec[j, f])
                for d in range(2):
                    T[nodes[j], f, d] = mean[j, f, d] + rng.standard_normal() / sd


@njit(cache=True)
def gamma_draws(s, shape, rate, start, rng):
    """``s[k] ~ Gamma(shape[k], rate[k])`` for k >= ``start`` in order, in place (numpy's
    ``rng.gamma(shape[start:], 1 / rate[start:])``, the same draws)."""
    rng = as_generator(rng)
    for k in range(start, s.size):
        s[k] = rng.gamma(shape[k], 1.0 / rate[k])


@njit(cache=True)
def noise_step(X, M, Fi, indicators, theta, T, y, s_x, a_sx, power, b_sx, rng):
    """The NoisePrecisions move in one call (:func:`.conditionals.s_x_conditional`, then the
    draws of :func:`gamma_draws`): shape ``a + power sum_i F_i``, rate ``b + sq / 2`` per
    node, ``b`` the state's rate; changes ``s_x`` in place."""
    rng = as_generator(rng)
    K1 = s_x.size
    sq = residual_node_sums(X, M, indicators, theta, T, y, K1)
    n = np.zeros(K1)
    for i in range(indicators.size):
        n[indicators[i]] += Fi[i]
    gamma_draws(s_x, a_sx + power * n, b_sx + 0.5 * sq, 1, rng)


@njit(cache=True)
def vertical_step(indicators, y, s_yv, a_syv, b_syv, rng):
    """The VerticalPrecisions move in one call (:func:`.conditionals.s_yv_conditional`):
    shape ``a + n_k / 2``, rate ``b + sum_i y_i2^2 / 2``; changes ``s_yv`` in place."""
    rng = as_generator(rng)
    K1 = s_yv.size
    n = np.zeros(K1)
    yy = np.zeros(K1)
    for i in range(indicators.size):
        n[indicators[i]] += 1.0
        yy[indicators[i]] += y[i, 1] ** 2
    gamma_draws(s_yv, a_syv + 0.5 * n, b_syv + 0.5 * yy, 1, rng)


@njit(cache=True)
def joint_precision_step(parents, theta, T, s_yh, s_T, a_sT, a_0T, b_sT, b_0T, rng):
    """The JointPrecisions move in one call (:func:`.conditionals.s_T_conditional`): shape
    ``a + |H_k| F``, rate ``b + sq / 2`` over each node's children, the root's with
    ``(a_0T, b_0T)``; changes ``s_T`` in place."""
    rng = as_generator(rng)
    K1, F = theta.shape
    sums = joint_node_sums(parents, theta, T, s_yh)
    shape = np.full(K1, a_sT)
    rate = np.full(K1, b_sT)
    shape[0], rate[0] = a_0T, b_0T
    kids = np.zeros(K1, dtype=np.int64)
    for k in range(1, K1):
        kids[parents[k]] += 1
    gamma_draws(s_T, shape + kids * F, rate + 0.5 * sums, 0, rng)
