"""Full-conditional updates of the stick-figure parameters (MODEL.md section 4).

Every function here takes ``(model, state, data, rng)`` and returns
``(state, n_proposed, n_accepted)``; none modifies its input arrays. Nodes are updated in
blocks that are conditionally independent given the rest, so each block is one vectorised
draw: translations by depth parity (a node's T couples only to its parent's and children's),
angles by depth parity x frame parity (with the I0 correction, theta_kf also couples to
theta_rho,f+1 and theta_c,f-1, which still have the other depth parity).
"""

from __future__ import annotations

import math

import numpy as np

from .. import tree as _tree
from ..distributions import log_i0, normal_logpdf, vonmises_sample
from ..prior import TreePrior
from .stickfigure import rotate, stick_lengths, y_conditional


def group_sum(labels, values, n_groups: int) -> np.ndarray:
    """Sum rows of ``values`` (first axis = items) into ``n_groups`` groups by ``labels``."""
    values = np.asarray(values, dtype=float)
    flat = values.reshape(values.shape[0], -1)
    out = np.zeros((n_groups, flat.shape[1]))
    if flat.shape[0]:
        onehot = np.zeros((n_groups, flat.shape[0]))
        onehot[labels, np.arange(flat.shape[0])] = 1.0
        out = onehot @ flat
    return out.reshape((n_groups,) + values.shape[1:])


def _residuals(model, state, data):
    """X, M, F_i and the per-marker residual x_if - R(theta_kf) y_i - T_kf."""
    X, M, Fi = model.observations(state, data)
    k = state.indicators
    res = X - rotate(state.theta[k], state.y[:, None, :]) - state.T[k]
    return X, M, Fi, res


def update_y(model, state, data, rng):
    """y_i | x_i, phi for every marker: Gaussian (MODEL.md section 4)."""
    I = state.indicators.size
    return model.sample_latents(state, data, np.arange(I), rng), I, I


def T_conditional(model, state, data, nodes):
    """Mean (n, F, 2) and precision (n, F) of T_k | rest for ``nodes`` (MODEL.md section 4).

    ``nodes`` must not contain a parent and its child (their conditionals are coupled).
    Precision ``s_rho,T + n_kf s_x + |H_k| s_kT``; mean
    ``[s_rho,T (R L + T)_rho + s_x sum_i (x_if - R_kf y_i) + s_kT sum_c (T_cf - R_kf L_k)] / prec``.
    """
    X, M, Fi = model.observations(state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    nodes = np.asarray(nodes, dtype=np.int64)
    L = stick_lengths(state.s_yh)
    RL = L[:, None, None] * np.stack([np.cos(state.theta), np.sin(state.theta)], axis=-1)
    n_kf = group_sum(c, M, K1)[nodes]  # (n, F)
    data_sum = group_sum(c, M[..., None] * (X - rotate(state.theta[c], state.y[:, None, :])),
                         K1)[nodes]  # (n, F, 2)
    n_children = np.bincount(p[1:], minlength=K1).astype(float)[nodes]
    child_sum = group_sum(p[1:], state.T[1:], K1)[nodes]
    par = p[nodes]
    parent_mean = RL[par] + state.T[par]
    sp = state.s_T[par][:, None]
    sk = state.s_T[nodes][:, None]
    hk = n_children[:, None]
    sx = state.s_x[nodes][:, None]
    prec = sp + n_kf * sx + hk * sk
    num = (sp[..., None] * parent_mean + sx[..., None] * data_sum
           + sk[..., None] * (child_sum - hk[..., None] * RL[nodes]))
    return num / prec[..., None], prec


def update_T(model, state, data, rng):
    """T_k | rest for all frames, in two vectorised half-sweeps by depth parity."""
    p = state.parents
    K1 = p.size
    depth = _tree.depths(p)
    for parity in (1, 0):
        nodes = np.flatnonzero((depth % 2 == parity) & (np.arange(K1) > 0))
        if nodes.size == 0:
            continue
        mean, prec = T_conditional(model, state, data, nodes)
        T = np.array(state.T)
        T[nodes] = mean + rng.standard_normal(mean.shape) / np.sqrt(prec)[..., None]
        state = state.replace(T=T)
    n = (K1 - 1) * state.T.shape[1]
    return state, n, n


def theta_proposal_terms(model, state, data):
    """The parts of eq. (20)-(21) that do not involve any angle: data and child joints."""
    X, M, Fi = model.observations(state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    d = M[..., None] * (X - state.T[c])
    y1, y2 = state.y[:, 0][:, None], state.y[:, 1][:, None]
    qa = group_sum(c, y1 * d[..., 0] + y2 * d[..., 1], K1)
    qb = group_sum(c, y1 * d[..., 1] - y2 * d[..., 0], K1)
    n_children = np.bincount(p[1:], minlength=K1).astype(float)
    child_T = group_sum(p[1:], state.T[1:], K1) - n_children[:, None, None] * state.T
    L = stick_lengths(state.s_yh)
    a0 = state.s_x[:, None] * qa + (state.s_T * L)[:, None] * child_T[..., 0]
    b0 = state.s_x[:, None] * qb + (state.s_T * L)[:, None] * child_T[..., 1]
    a0[0] = b0[0] = 0.0
    return a0, b0


def theta_prior_terms(model, theta, parents):
    """The von Mises neighbour parts of eq. (20)-(21) for every (node, frame)."""
    h = model.hyper
    K1, F = theta.shape
    cos, sin = np.cos(theta), np.sin(theta)
    par = parents.clip(0)
    a = h.kappa_rho * (cos[par] + group_sum(parents[1:], cos[1:], K1))
    b = h.kappa_rho * (sin[par] + group_sum(parents[1:], sin[1:], K1))
    a[:, 1:] += h.kappa_nd * cos[:, :-1]
    a[:, :-1] += h.kappa_nd * cos[:, 1:]
    b[:, 1:] += h.kappa_nd * sin[:, :-1]
    b[:, :-1] += h.kappa_nd * sin[:, 1:]
    return a, b


def theta_correction(model, theta, parents):
    """g(theta_kf) of MODEL.md section 4 at every (node, frame), using ``theta`` as given.

    ``g = -log I0(r_k,f+1) [f < F] - sum_c log I0(r_cf) [f > 1]`` with
    ``r_k,f+1 = |kappa_nd e^{i theta_kf} + kappa_rho e^{i theta_rho,f+1}|`` and
    ``r_cf = |kappa_nd e^{i theta_c,f-1} + kappa_rho e^{i theta_kf}|``.
    """
    h = model.hyper
    K1, F = theta.shape
    par = parents.clip(0)
    g = np.zeros((K1, F))
    # own next frame: r_{k,f+1}(theta_kf)
    r_next = np.hypot(h.kappa_nd * np.cos(theta[:, :-1]) + h.kappa_rho * np.cos(theta[par, 1:]),
                      h.kappa_nd * np.sin(theta[:, :-1]) + h.kappa_rho * np.sin(theta[par, 1:]))
    g[:, :-1] -= log_i0(r_next)
    # children at frame f > 1: r_cf(theta_kf), summed into the parent k
    kids = np.arange(1, K1)
    tk = theta[parents[kids], 1:]
    r_child = np.hypot(h.kappa_nd * np.cos(theta[kids, :-1]) + h.kappa_rho * np.cos(tk),
                       h.kappa_nd * np.sin(theta[kids, :-1]) + h.kappa_rho * np.sin(tk))
    g[:, 1:] -= group_sum(parents[kids], log_i0(r_child), K1)
    g[0] = 0.0
    return g


def update_theta(model, state, data, rng, correction: bool = True):
    """theta_kf: eq. (19) as an independence proposal, MH-corrected by g (MODEL.md section 4).

    Four vectorised quarter-sweeps (depth parity x frame parity) whose sites are
    conditionally independent. ``correction=False`` accepts every eq. (19) draw, which is the
    paper's approximate update (it does not leave the exact joint invariant).
    """
    p = state.parents
    K1, F = state.theta.shape
    if K1 == 1:
        return state, 0, 0
    depth = _tree.depths(p)
    a0, b0 = theta_proposal_terms(model, state, data)
    theta = np.array(state.theta)
    frames = np.arange(F)
    n_prop = n_acc = 0
    for dpar in (1, 0):
        rows = np.flatnonzero((depth % 2 == dpar) & (np.arange(K1) > 0))
        if rows.size == 0:
            continue
        for fpar in (0, 1):
            cols = frames[frames % 2 == fpar]
            a, b = theta_prior_terms(model, theta, p)
            a = (a + a0)[np.ix_(rows, cols)]
            b = (b + b0)[np.ix_(rows, cols)]
            prop = vonmises_sample(np.arctan2(b, a), np.hypot(a, b), rng)
            n_prop += prop.size
            if correction:
                g_old = theta_correction(model, theta, p)[np.ix_(rows, cols)]
                cand = np.array(theta)
                cand[np.ix_(rows, cols)] = prop
                g_new = theta_correction(model, cand, p)[np.ix_(rows, cols)]
                accept = np.log(rng.random(prop.shape)) < g_new - g_old
            else:
                accept = np.ones(prop.shape, dtype=bool)
            n_acc += int(accept.sum())
            block = theta[np.ix_(rows, cols)]
            theta[np.ix_(rows, cols)] = np.where(accept, prop, block)
    return state.replace(theta=theta), n_prop, n_acc


def s_x_conditional(model, state, data):
    """Shape and rate (K+1,) of s_x,k | rest: Gamma(a + sum_i F_i, b + 1/2 sum |x - R y - T|^2)."""
    h = model.hyper
    X, M, Fi, res = _residuals(model, state, data)
    K1 = state.parents.size
    c = state.indicators
    shape = h.a_sx + np.bincount(c, weights=Fi, minlength=K1)
    rate = h.b_sx + 0.5 * np.bincount(c, weights=np.sum(M * np.sum(res**2, -1), 1),
                                      minlength=K1)
    return shape, rate


def s_yv_conditional(model, state, data):
    """Shape and rate of s_yv,k | y: Gamma(a + n_k/2, b + 1/2 sum y_i2^2)."""
    h = model.hyper
    K1 = state.parents.size
    c = state.indicators
    shape = h.a_syv + 0.5 * np.bincount(c, minlength=K1)
    rate = h.b_syv + 0.5 * np.bincount(c, weights=state.y[:, 1] ** 2, minlength=K1)
    return shape, rate


def s_T_conditional(model, state, data):
    """Shape and rate of s_T,k | children: Gamma(a + |H_k| F, b + 1/2 sum |T_c - R L - T_k|^2).

    The root (k = 0) uses (a_0T, b_0T), with L = 0 and T = 0.
    """
    h = model.hyper
    p = state.parents
    K1, F = state.theta.shape
    ends = model.joint_means(state)
    kids = np.arange(1, K1)
    sq = np.sum((state.T[kids] - ends[p[kids]]) ** 2, axis=(1, 2))
    n_children = np.bincount(p[kids], minlength=K1)
    a = np.full(K1, h.a_sT)
    b = np.full(K1, h.b_sT)
    a[0], b[0] = h.a_0T, h.b_0T
    return a + n_children * F, b + 0.5 * np.bincount(p[kids], weights=sq, minlength=K1)


def _gamma_update(field, conditional, root: bool):
    def update(model, state, data, rng):
        shape, rate = conditional(model, state, data)
        s = np.array(getattr(state, field))
        start = 0 if root else 1
        s[start:] = rng.gamma(shape[start:], 1.0 / rate[start:])
        n = s.size - start
        return state.replace(**{field: s}), n, n

    update.__name__ = f"update_{field}"
    update.__doc__ = f"Draw {field} from its Gamma full conditional ({conditional.__name__})."
    return update


update_s_x = _gamma_update("s_x", s_x_conditional, root=False)
update_s_yv = _gamma_update("s_yv", s_yv_conditional, root=False)
update_s_T = _gamma_update("s_T", s_T_conditional, root=True)


def s_yh_elements(state):
    """The nodes whose s_yh is slice-sampled (all non-root nodes)."""
    return range(1, state.parents.size)


def s_yh_get(state, k):
    """The slice coordinate u = log s_yh of node k."""
    return float(np.log(state.s_yh[k]))


def s_yh_set(state, k, u):
    s = np.array(state.s_yh)
    s[k] = np.exp(u)
    return state.replace(s_yh=s)


def _s_yh_terms(state, k, sy, syy):
    """What u = log s_yh,k's conditional depends on besides the hyperparameters:
    ``(n, sy, syy, A, B, s_kT)`` with n the node's marker count, sy and syy the sums of
    y_i1 and y_i1^2 over them, A = sum_c sum_f (T_cf - T_kf) . e_kf over its children c
    (e the stick's direction) and B = (number of children) x F."""
    n = float(np.count_nonzero(state.indicators == k))
    kids = np.flatnonzero(state.parents == k)
    e = np.stack([np.cos(state.theta[k]), np.sin(state.theta[k])], axis=-1)
    A = float(np.sum((state.T[kids] - state.T[k]) * e)) if kids.size else 0.0
    B = float(kids.size * state.theta.shape[1])
    return n, float(sy), float(syy), A, B, float(state.s_T[k])


def s_yh_log_conditional(model, state, data, k):
    """log p(u = log s_yh,k | rest) up to a constant (MODEL.md section 4), as a function of u.

    ``a u - b e^u + sum_i log N(y_i1 | 3 e^{-u/2}, e^{-u})
    + sum_c sum_f log N(T_cf | R_kf [6 e^{-u/2}, 0] + T_kf, I / s_kT)``.
    """
    h = model.hyper
    y1 = state.y[state.indicators == k, 0]
    n, sy, syy, A, B, sT = _s_yh_terms(state, k, y1.sum(), np.dot(y1, y1))

    def logf(u):
        eu = np.exp(u)
        l = 6.0 * np.exp(-0.5 * u)
        return float(h.a_syh * u - h.b_syh * eu + 0.5 * n * u
                     - 0.5 * (eu * syy - 6.0 * np.exp(0.5 * u) * sy + 9.0 * n)
                     + sT * (l * A - 0.5 * l * l * B))

    return logf


def s_yh_laplace(model, terms, u0: float, max_iter: int = 50):
    """The Laplace approximation ``(mode, sd)`` of u = log s_yh's conditional
    (:func:`s_yh_log_conditional`) from its :func:`_s_yh_terms`, found by Newton's method
    from u0.

    Written out, ``log p(u) = c u - C e^u + 3 sy e^{u/2} + 6 s_T A e^{-u/2} - 18 s_T B e^{-u}``
    (+ const) with c = a_syh + n/2 and C = b_syh + syy/2: the length l = 6 e^{-u/2} enters
    both the markers' mean position along the stick and the children's joints. Where the
    curvature is not negative, Newton steps are replaced by half-unit steps uphill. The
    split-merge scan proposes u from this Gaussian (MODEL.md section 6): unlike a Gamma in
    s_yh with the current length held fixed, it moves the length to where the markers and
    the children's joints put it.
    """
    h = model.hyper
    n, sy, syy, A, B, sT = terms
    c, C = h.a_syh + 0.5 * n, h.b_syh + 0.5 * syy

    def derivatives(u):
        eu, eh, emh, em = math.exp(u), math.exp(0.5 * u), math.exp(-0.5 * u), math.exp(-u)
        grad = c - C * eu + 1.5 * sy * eh - 3.0 * sT * A * emh + 18.0 * sT * B * em
        curv = -C * eu + 0.75 * sy * eh + 1.5 * sT * A * emh - 18.0 * sT * B * em
        return grad, curv

    u = float(u0)
    for _ in range(max_iter):
        grad, curv = derivatives(u)
        step = math.copysign(0.5, grad) if curv >= 0 else max(-1.0, min(1.0, -grad / curv))
        u += step
        if abs(step) < 1e-9:
            break
    curv = derivatives(u)[1]
    return u, (1.0 / math.sqrt(-curv) if curv < 0 else 1.0)


def update_growth(model, state, data, rng):
    """lambda | K by Escobar & West (1995) when the model has a growth prior; else fixed."""
    gp = model.hyper.growth_prior
    if gp is None:
        return state, 0, 0
    lam = TreePrior(state.growth).update_growth(state.parents.size - 1, state.indicators.size,
                                                rng, gp[0], gp[1])
    return state.replace(growth=lam), 1, 1


def update_missing(model, state, data, rng):
    """Imputed x_if ~ N(R y_i + T, I / s_x) at unobserved entries (``missing="impute"``)."""
    if model.missing != "impute" or not data.has_missing:
        return state, 0, 0
    c = state.indicators
    I, F = data.mask.shape
    x = (rotate(state.theta[c], state.y[:, None, :]) + state.T[c]
         + rng.standard_normal((I, F, 2)) / np.sqrt(state.s_x[c])[:, None, None])
    n = int((~data.mask).sum())
    return state.replace(x_missing=np.where(data.mask[..., None], 0.0, x)), n, n


__all__ = [
    "group_sum",
    "s_yh_log_conditional",
    "theta_correction",
    "update_T",
    "update_growth",
    "update_missing",
    "update_s_T",
    "update_s_x",
    "update_s_yv",
    "update_theta",
    "update_y",
    "y_conditional",
]


# -- restricted scans with densities (split-merge launch and final scans; MODEL.md sec. 6) --
def _vm_logpdf(theta, mu, kappa):
    from ..distributions import vonmises_logpdf

    return vonmises_logpdf(theta, mu, kappa)


def T_marginal_conditional(model, state, data, k: int):
    """Mean (F, 2) and precision (2F, 2F) of T_k given everything but y_k (see
    :func:`T_marginal_canonical`)."""
    h, Lam = T_marginal_canonical(model, state, data, k)
    F = state.theta.shape[1]
    return np.linalg.solve(Lam, h).reshape(F, 2), Lam


def T_marginal_canonical(model, state, data, k: int):
    """The Gaussian of T_k (all frames jointly) given theta, the precisions, the parent and
    the children, with the local positions y of k's markers integrated out.

    Each marker contributes ``P^T (R D R^T + I/s_x)^{-1} P`` (the Woodbury form of MODEL.md
    section 3), which couples the frames through the shared y_i. Returns the canonical form:
    the precision matrix Lam (2F, 2F) over the frames' stacked (x, y) coordinates and
    h = Lam @ mean (2F,).
    """
    X, M, Fi = model.observations(state, data)
    p = state.parents
    F = state.theta.shape[1]
    L = stick_lengths(state.s_yh)
    RL = L[:, None, None] * np.stack([np.cos(state.theta), np.sin(state.theta)], axis=-1)
    rho = p[k]
    s_rho = state.s_T[rho]
    lam = np.full(2 * F, s_rho)
    h = (s_rho * (RL[rho] + state.T[rho])).ravel()
    kids = np.flatnonzero(p == k)
    if kids.size:
        lam += kids.size * state.s_T[k]
        h += state.s_T[k] * (state.T[kids] - RL[k]).sum(axis=0).ravel()
    Lam = np.diag(lam)
    members = np.flatnonzero(state.indicators == k)
    if members.size:
        sx = state.s_x[k]
        m = M[members]  # (n, F)
        Lam[np.arange(2 * F), np.arange(2 * F)] += sx * np.repeat(m.sum(axis=0), 2)
        cos, sin = np.cos(state.theta[k]), np.sin(state.theta[k])
        R = np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)  # (F, 2, 2)
        D = np.array([1.0 / state.s_yh[k], 1.0 / state.s_yv[k]])
        C = 1.0 / (1.0 / D[None, :] + sx * Fi[members][:, None])  # (n, 2)
        r = (X[members] - rotate(state.theta[k], np.array([0.5 * L[k], 0.0]))) * m[..., None]
        u = np.einsum("fad,nfa->nd", R, r)  # Q_n^T r_n
        # sum_n Q_n C_n Q_n^T = sum_d (R[:, :, d] outer R[:, :, d]) * G_d, with the F x F
        # G_d = m^T diag(C[:, d]) m (matrix products: O(n F^2) in BLAS, not a 4-index sum)
        Lam4 = Lam.reshape(F, 2, F, 2)
        for d in range(2):
            G = (m * C[:, d, None]).T @ m
            Rd = R[:, :, d]
            Lam4 -= sx**2 * (Rd[:, :, None, None] * Rd[None, None, :, :]
                             * G[:, None, :, None])
            h -= sx**2 * (Rd * (m.T @ (C[:, d] * u[:, d]))[:, None]).ravel()
        h += sx * r.sum(axis=0).ravel()
    return h, Lam


def theta_T_marginal_terms(model, state, data, k: int, ys=None):
    """The (a, b) of the von Mises in theta_kf with T_kf integrated out, y held fixed.

    Given y, every factor that involves T_kf (the node's data, its own prior around the
    parent's end, its children's joints) is Gaussian in T_kf with a precision P that does
    not depend on theta, and integrating T_kf out leaves ``a cos theta + b sin theta``: a
    von Mises likelihood per frame. With T and theta strongly correlated (a stick turns
    about its joint), this is the proposal that keeps split-merge's reverse densities
    reasonable (MODEL.md section 6). Returns two (F,) arrays; the prior's neighbour terms
    (:func:`theta_prior_terms`) are added by the caller. ``ys`` (..., n_k, 2) evaluates them
    for other local positions of k's markers than ``state.y`` (a batch: (..., F) arrays).
    """
    X, M, _ = model.observations(state, data)
    p = state.parents
    L = stick_lengths(state.s_yh)
    Lk = np.array([L[k], 0.0])
    rho = p[k]
    end_rho = rotate(state.theta[rho], np.array([L[rho], 0.0])) + state.T[rho]  # (F, 2)
    members = np.flatnonzero(state.indicators == k)
    kids = np.flatnonzero(p == k)
    sx, sT = state.s_x[k], state.s_T[k]
    m = M[members].astype(float)  # (n, F)
    xs = X[members] * m[..., None]
    ys = state.y[members] if ys is None else np.asarray(ys, dtype=float)  # (..., n, 2)
    n_f = m.sum(axis=0)
    P = sx * n_f + state.s_T[rho] + kids.size * sT  # (F,)
    A0 = sx * xs.sum(axis=0) + state.s_T[rho] * end_rho + sT * state.T[kids].sum(axis=0)
    B = sx * np.einsum("nf,...nd->...fd", m, ys) + kids.size * sT * Lk  # (..., F, 2), local

    def dot(u, v):
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]

    def cross(u, v):
        return u[..., 1] * v[..., 0] - u[..., 0] * v[..., 1]

    Tc = state.T[kids]  # (h, F, 2)
    yb = ys[..., :, None, :]  # (..., n, 1, 2) against xs (n, F, 2)
    a = (sx * dot(xs, yb).sum(axis=-2) + sT * dot(Tc, Lk).sum(axis=0) - dot(A0, B) / P)
    b = (sx * cross(xs, yb).sum(axis=-2) + sT * cross(Tc, Lk).sum(axis=0) - cross(A0, B) / P)
    return a, b


def _mvn_draw_logpdf(h, Lam, rng, value=None):
    """Draw from N(Lam^{-1} h, Lam^{-1}) (or take ``value``, (F, 2)) and return (value as
    (F, 2), log density), with one Cholesky factorisation (LAPACK directly: at the arm's
    size the wrappers' overhead exceeds the arithmetic)."""
    from scipy.linalg.lapack import dpotrf, dtrtrs

    U, info = dpotrf(Lam, lower=0)  # Lam = U^T U
    if info != 0:
        raise np.linalg.LinAlgError("T's precision is not positive definite")
    w, _ = dtrtrs(U, h, lower=0, trans=1)  # U^T w = h
    flat, _ = dtrtrs(U, w, lower=0)  # the mean
    if value is None:
        v = flat + dtrtrs(U, rng.standard_normal(flat.size), lower=0)[0]
    else:
        v = np.asarray(value, dtype=float).ravel()
    w = U @ (v - flat)
    logpdf = (np.sum(np.log(np.diag(U))) - 0.5 * flat.size * np.log(2 * np.pi)
              - 0.5 * float(w @ w))
    return v.reshape(-1, 2), float(logpdf)


def param_scan(model, state, data, nodes, markers, rng, target=None):
    """One scan over the parameters of ``nodes`` with y integrated out, returning
    ``(state, log q)``: the log density of the values it produced (MODEL.md section 6).

    For each node in the given order: theta from eq. (19) with T integrated out
    (:func:`theta_T_marginal_terms`, every y_i at its conditional mean; odd, then even
    frames); T from its y-marginal Gaussian (:func:`T_marginal_conditional`); s_x and s_yv
    from Gamma proposals with the expected sufficient statistics under y's conditional;
    log s_yh from the Laplace approximation of its conditional with those statistics
    (:func:`s_yh_laplace`); then s_T from its exact Gamma conditional, given the length just
    drawn. These are proposals with known densities (the
    split-merge acceptance ratio corrects them). With ``target``, nothing is drawn: the scan
    moves to the target's values and returns their density. ``markers`` is unused (y is
    integrated out); the split-merge move redraws the latents after an accepted proposal.
    """
    from ..distributions import gamma_logpdf

    h = model.hyper
    logq = 0.0
    F = state.theta.shape[1]
    # one working copy of the fields the scan changes, updated in place
    state = state.replace(**{f: np.array(getattr(state, f)) for f in _SCANNED})
    X, M, Fi = model.observations(state, data)
    for node in nodes:
        node = int(node)
        members = np.flatnonzero(state.indicators == node)
        kids = np.flatnonzero(state.parents == node)
        # theta with T integrated out, y at its conditional mean under the current values
        if members.size:
            state.y[members] = _y_conditional_node(X, M, Fi, state, node, members)[0]
        a0, b0 = theta_T_marginal_terms(model, state, data, node)
        for fpar in (0, 1):
            cols = np.arange(fpar, F, 2)
            a1, b1 = _theta_prior_terms_node(model, state.theta, state.parents, node, kids)
            a = a0[cols] + a1[cols]
            b = b0[cols] + b1[cols]
            mu, kap = np.arctan2(b, a), np.hypot(a, b)
            th_new = (target.theta[node, cols] if target is not None
                      else vonmises_sample(mu, kap, rng))
            logq += float(np.sum(_vm_logpdf(th_new, mu, kap)))
            state.theta[node, cols] = th_new
        # T given theta (y integrated out)
        hT, Lam = T_marginal_canonical(model, state, data, node)
        Tk, lq = _mvn_draw_logpdf(hT, Lam, rng, None if target is None else target.T[node])
        logq += lq
        state.T[node] = Tk
        # precisions: Gamma proposals with expected statistics under y | x, phi
        ym, ysd = _y_conditional_node(X, M, Fi, state, node, members)
        res = X[members] - rotate(state.theta[node], ym[:, None, :]) - state.T[node]
        ss_x = np.sum(M[members] * (np.sum(res**2, -1) + np.sum(ysd**2, -1)[:, None]))
        shapes_rates = {
            "s_x": (h.a_sx + Fi[members].sum(), h.b_sx + 0.5 * ss_x),
            "s_yv": (h.a_syv + 0.5 * members.size,
                     h.b_syv + 0.5 * np.sum(ym[:, 1] ** 2 + ysd[:, 1] ** 2)),
        }
        for field in ("s_x", "s_yv"):
            shape, rate = shapes_rates[field]
            v = (getattr(target, field)[node] if target is not None
                 else rng.gamma(shape, 1.0 / rate))
            logq += float(gamma_logpdf(v, shape, rate))
            getattr(state, field)[node] = v
        # s_yh (the length): Laplace in log s_yh with the expected y statistics
        terms = _s_yh_terms(state, node, ym[:, 0].sum(),
                            np.sum(ym[:, 0] ** 2 + ysd[:, 0] ** 2))
        mode, sd = s_yh_laplace(model, terms, math.log(state.s_yh[node]))
        u = (math.log(target.s_yh[node]) if target is not None
             else mode + sd * rng.standard_normal())
        logq += float(normal_logpdf(u, mode, sd**-2)) - u  # density of s_yh = e^u
        state.s_yh[node] = math.exp(u)
        # s_T from its exact conditional, given the length just drawn
        shape_T, rate_T = s_T_conditional(model, state, data)
        v = target.s_T[node] if target is not None else rng.gamma(shape_T[node],
                                                                  1.0 / rate_T[node])
        logq += float(gamma_logpdf(v, shape_T[node], rate_T[node]))
        state.s_T[node] = v
    return state, logq


_SCANNED = ("theta", "T", "s_x", "s_yv", "s_T", "s_yh", "y")


def _y_conditional_node(X, M, Fi, state, node, members):
    """:func:`y_conditional` for the markers ``members`` of ``node``."""
    k = np.full(members.size, node)
    return y_conditional(X[members], M[members], Fi[members], state.s_x[k], state.s_yh[k],
                         state.s_yv[k], state.T[k], state.theta[k])


def _theta_prior_terms_node(model, theta, parents, node, kids):
    """Row ``node`` of :func:`theta_prior_terms` (its parent, children and neighbours)."""
    h = model.hyper
    cos, sin = np.cos(theta[node]), np.sin(theta[node])
    rho = parents[node]
    a = h.kappa_rho * (np.cos(theta[rho]) + np.cos(theta[kids]).sum(axis=0))
    b = h.kappa_rho * (np.sin(theta[rho]) + np.sin(theta[kids]).sum(axis=0))
    a[1:] += h.kappa_nd * cos[:-1]
    a[:-1] += h.kappa_nd * cos[1:]
    b[1:] += h.kappa_nd * sin[:-1]
    b[:-1] += h.kappa_nd * sin[1:]
    return a, b
