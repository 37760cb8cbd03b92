"""The split-merge parameter scan of the 3-D model with its density (docs/model.md sections
6 and 10): for each node with markers, the launch rolled about the stick's axis by an
auxiliary angle (:class:`_Roll`), then y at its conditional mean, rotations from their
matrix Fisher conditionals with T integrated out (even then odd frames), T given them from
its Gaussian with y integrated out, Gamma proposals for s_x and s_yv with y's expected
statistics, log s_yh from a Laplace approximation, s_T from its conditional."""

from __future__ import annotations

import math

import numpy as np

from ...core import backend
from ...core.distributions import gamma_logpdf, normal_logpdf
from ...core.matrix_fisher import mf_draw, mf_log_normaliser
from ...core.special import vonmises_logpdf1
from ...core.vonmises import vonmises_one
from ..stick2d.conditionals import s_yh_laplace
from ..stick2d.conditioning import positive_definite
from ..stick2d.hyper import rates
from ..stick2d.scan import mvn_draw_logpdf, mvn_draw_logpdf_lowrank, scanned_copy
from .conditionals import (
    T_marginal_factors,
    rotation_prior_terms,
    rotation_T_marginal_terms,
    s_T_conditional,
)
from .fits import roll_about_x
from .likelihood import observations, y_conditional
from .scan_kernels import scan_nodes
from .state import directions

__all__ = ["SCANNED", "param_scan"]

SCANNED = ("R", "T", "s_x", "s_yv", "s_T", "s_yh", "y")  # what a scan changes


def _y_node(X, M, Fi, state, node, members):
    k = np.full(members.size, node)
    return y_conditional(X[members], M[members], Fi[members], state.s_x[k], state.s_yh[k],
                         state.s_yv[k], state.T[k], state.R[k])


def _rotations(model, state, A0, node, rng, target) -> float:
    """The rotations of ``node`` (in place on ``state.R``), even then odd frames, from
    MF(prior terms + A0) with their log density (the oracle of
    :func:`.kernels.scan_rotations`)."""
    logq = 0.0
    F = state.R.shape[1]
    for fpar in (0, 1):
        A = rotation_prior_terms(model, state.R, state.parents)[node] + A0
        for f in range(fpar, F, 2):
            R_new = (target.R[node, f] if target is not None
                     else mf_draw(backend.generator(rng), np.ascontiguousarray(A[f])))
            logq += float(np.sum(A[f] * R_new) - mf_log_normaliser(np.ascontiguousarray(A[f])))
            state.R[node, f] = R_new
    return logq


def _roll_vm(S) -> tuple[float, float]:
    """``(mu, kappa)`` with ``sum_ij S_ij Rx(psi)_ij = S_00 + kappa cos(psi - mu)``."""
    c, s = S[1, 1] + S[2, 2], S[2, 1] - S[1, 2]
    return float(np.arctan2(s, c)), float(np.hypot(s, c))


def psi_of(R_launch, R) -> float:
    """The common roll of rotations R (F, 3, 3) about their local x axis relative to
    ``R_launch``: the angle maximising ``sum_f tr((R_launch,f Rx(psi))^T R_f)``."""
    return _roll_vm(np.einsum("fba,fbc->ac", R_launch, R))[0]


class _Roll:
    """The scan's auxiliary roll of one stick (docs/model.md section 10).

    Rolling a stick about its own axis (``R_kf -> R_kf Rx(psi)``, ``y -> Rx(-psi) y``)
    changes neither the data term nor y's prior, so only the rotation prior pins the common
    roll, while a scan that draws R given y holds it where the launch put it. So the launch
    is first rolled by psi ~ q = vM(psi*, kappa_q), the roll the parent's and children's
    matrix Fisher terms prefer (their exact dependence on a common roll). The final values'
    density then needs an integral over psi; instead an auxiliary psi ~ h(. | R) =
    vM(psi(R), kappa_h) joins the target (psi(R): R's roll relative to the launch,
    :func:`psi_of`; kappa_h: the data's roll concentration, sum_f s_x sum_i (y_i2^2 + y_i3^2)
    over the observed markers, plus kappa_q), and each scan's log density gains
    ``log q(psi) - log h(psi | R)``: forward with psi the roll drawn, in reverse with psi drawn
    from h given the target (an extended-space Metropolis-Hastings ratio, exact)."""

    def __init__(self, model, state, M, node, members):
        h = model.hyper
        R, p = state.R, state.parents
        B = h.kappa_rho * (R[p[node]] + R[p == node].sum(axis=0))
        self.mu, self.k_q = _roll_vm(np.einsum("fba,fbc->ac", R[node], B))
        yt = state.y[members, 1] ** 2 + state.y[members, 2] ** 2
        self.k_h = self.k_q + float(state.s_x[node] * np.sum(M[members].T @ yt))

    def turn(self, state, node, members, rng, target) -> float:
        """Roll the launch (in place) by psi drawn from q (forward) or from h given the
        target (reverse); returns log q(psi)."""
        if target is None:
            psi = vonmises_one(backend.generator(rng), self.mu, self.k_q)
        else:
            psi = vonmises_one(backend.generator(rng), psi_of(state.R[node], target.R[node]),
                               self.k_h)
        self.psi = psi
        Q = roll_about_x(psi)
        state.R[node] = state.R[node] @ Q
        state.y[members] = state.y[members] @ Q
        return vonmises_logpdf1(psi, self.mu, self.k_q)

    def log_h(self, rho: float) -> float:
        """log h(psi | R) for the stick's final roll ``rho`` relative to the launch."""
        return vonmises_logpdf1(self.psi, rho, self.k_h)


def param_scan(model, state, data, nodes, markers, rng, *, target=None):
    """One scan over the parameters of ``nodes`` (module docstring), returning ``(state,
    log q)``: the log density of the values it produced (with the auxiliary roll's terms,
    :class:`_Roll`); with ``target`` the scan moves to the target's values, drawing only
    the auxiliary roll, and returns their density. ``markers`` is unused (y is integrated
    out in the split-merge acceptance ratio). The compiled backend runs
    :func:`.scan_kernels.scan_nodes` (the same draws)."""
    state = scanned_copy(state, SCANNED)
    X, M, Fi = observations(model, state, data)
    with positive_definite(state):
        if not backend.compiled():
            return state, _param_scan_numpy(model, state, data, X, M, Fi, nodes, rng, target)
        h, r = model.hyper, rates(model.hyper, state)
        t = state if target is None else target
        logq = scan_nodes(
            backend.frozen(X), backend.frozen(M), backend.frozen(Fi),
            *backend.ints(state.parents, state.indicators), state.R, state.T, state.s_x,
            state.s_yh, state.s_yv, state.s_T, state.y, *backend.ints(nodes), h.kappa_rho,
            h.kappa_nd, h.a_sx, h.a_syh, h.a_syv, h.a_sT, h.a_0T, r.s_x, r.s_yh, r.s_yv,
            r.s_T, r.root_T, backend.generator(rng), target is not None,
            *backend.fields(t, ("R", "T", "s_x", "s_yh", "s_yv", "s_T")))
    return state, float(logq)


def _param_scan_numpy(model, state, data, X, M, Fi, nodes, rng, target) -> float:
    """The numpy body of :func:`param_scan` (the oracle of :func:`.scan_kernels.scan_nodes`),
    changing ``state``'s working arrays in place; returns log q."""
    h = model.hyper
    r = rates(h, state)
    F = state.T.shape[1]
    logq = 0.0
    for node in nodes:
        node = int(node)
        members = np.flatnonzero(state.indicators == node)
        kids = np.flatnonzero(state.parents == node)
        if members.size:
            launch_R, roll = state.R[node].copy(), _Roll(model, state, M, node, members)
            logq += roll.turn(state, node, members, rng, target)
            state.y[members] = _y_node(X, M, Fi, state, node, members)[0]
        A0 = rotation_T_marginal_terms(model, state, data, node)
        logq += _rotations(model, state, A0, node, rng, target)
        if members.size:
            logq -= roll.log_h(psi_of(launch_R, state.R[node]))
        # T given R with y integrated out (the frames coupled through the shared y)
        hT, D, W = T_marginal_factors(model, state, data, node)
        value = None if target is None else target.T[node]
        if W.shape[1] < W.shape[0]:  # rank below 3F: Woodbury
            T_new, lq = mvn_draw_logpdf_lowrank(hT, D, W, rng, value, n_dims=3)
        else:
            T_new, lq = mvn_draw_logpdf(hT, np.diag(D) - W @ W.T, rng, value, n_dims=3)
        logq += lq
        state.T[node] = T_new
        ym, ysd = _y_node(X, M, Fi, state, node, members)
        res = (X[members] - np.einsum("fab,nb->nfa", state.R[node], ym) - state.T[node])
        ss_x = np.sum(M[members] * (np.sum(res**2, -1) + np.sum(ysd**2, -1)[:, None]))
        shapes_rates = {
            "s_x": (h.a_sx + 1.5 * Fi[members].sum(), r.s_x + 0.5 * ss_x),
            "s_yv": (h.a_syv + members.size,
                     r.s_yv + 0.5 * np.sum(ym[:, 1:] ** 2 + ysd[:, 1:] ** 2)),
        }
        for field in ("s_x", "s_yv"):
            shape, rate = shapes_rates[field]
            v = (getattr(target, field)[node] if target is not None
                 else rng.gamma(shape, 1.0 / rate))
            logq += float(gamma_logpdf(v, shape, rate))
            getattr(state, field)[node] = v
        e = directions(state.R[node])
        A_len = float(np.sum((state.T[kids] - state.T[node]) * e)) if kids.size else 0.0
        terms = (float(members.size), float(ym[:, 0].sum()),
                 float(np.sum(ym[:, 0] ** 2 + ysd[:, 0] ** 2)), A_len, float(kids.size * F),
                 float(state.s_T[node]))
        mode, sd = s_yh_laplace(model, state, terms, math.log(state.s_yh[node]))
        u = (math.log(target.s_yh[node]) if target is not None
             else mode + sd * rng.standard_normal())
        logq += float(normal_logpdf(u, mode, sd**-2)) - u  # density of s_yh = e^u
        state.s_yh[node] = math.exp(u)
        shape_T, rate_T = s_T_conditional(model, state, data)
        v = target.s_T[node] if target is not None else rng.gamma(shape_T[node],
                                                                  1.0 / rate_T[node])
        logq += float(gamma_logpdf(v, shape_T[node], rate_T[node]))
        state.s_T[node] = v
    return logq
