"""A fit against known groups of markers: body parts from standard marker names, and the
posterior distribution of how well the sticks match them (docs/diagnostics.md)."""

from __future__ import annotations

import csv
import dataclasses
import re

import numpy as np

from .scores import adjusted_rand_index, purity

__all__ = ["BODY_PARTS", "LIMBS", "LabelScores", "body_parts", "label_scores", "read_groups"]

BODY_PARTS = ("left arm", "right arm", "left leg", "right leg", "torso", "pelvis", "head")
LIMBS = BODY_PARTS[:4]

# marker names of the CMU set (LUPA, RKNE, C7, ...) and of OpenSim-style sets (R.Elbow,
# L.TH1, S2, ...), by the part of the body they sit on; the shoulder markers sit on the
# shoulder girdle and count with the torso
_ARM = r"UPA|ELB|FRM|WRA|WRB|WRI|FIN|HAND|BICEPS|ELBOW|FOREARM|WRIST|UPARM|RAD|ULN"
_LEG = r"THI|KNE|SHN|TIB|ANK|HEE|TOE|MT\d|TH\d|SH\d|KNEE|ANKLE|HEEL|THIGH|SHANK|CAL"
_PELVIS = r"FWT|BWT|ASI|PSI|ASIS|PSIS|SACR|S2|HIP"
_HEAD = r"FHD|BHD|HEAD|TOP|EAR"
_TORSO = r"C7|T10|T8|CLAV|STRN|RBAC|LBAC|SHO|SHOULDER|CLAVICLE|STERNUM|NECK|BACK"


def _part(name: str) -> str | None:
    n = re.sub(r"^[^:]*:", "", name).upper().replace("_", ".")
    side = {"L": "left", "R": "right"}.get(n[:1]) if re.match(r"^[LR]([.\-]|[A-Z])", n) else None
    core = re.sub(r"^[LR][.\-]?", "", n) if side else n
    for pattern, part in ((_TORSO, "torso"), (_PELVIS, "pelvis"), (_HEAD, "head")):
        if re.fullmatch(rf"(?:{pattern})\d*", core) or re.fullmatch(rf"(?:{pattern})\d*", n):
            return part
    if side and re.fullmatch(rf"(?:{_ARM})\d*", core):
        return f"{side} arm"
    if side and re.fullmatch(rf"(?:{_LEG})\d*", core):
        return f"{side} leg"
    return None


def body_parts(names) -> np.ndarray:
    """The body part (an index into :data:`BODY_PARTS`, 1-based; 0 where the name is not
    known) of each marker, from standard marker names (the CMU set, Plug-in-Gait-like and
    OpenSim-style names)."""
    return np.array([BODY_PARTS.index(p) + 1 if (p := _part(str(n))) else 0 for n in names])


def read_groups(path, names) -> tuple[np.ndarray, list[str]]:
    """Groups from a file of ``name,group`` lines (a header line is allowed): ``(labels,
    group names)``, labels 1-based in the order groups first appear, 0 for unlisted
    markers."""
    mapping = {}
    with open(path, newline="") as fh:
        for n, row in enumerate(csv.reader(fh), start=1):
            if not row or (n == 1 and [c.strip().lower() for c in row[:2]] == ["name", "group"]):
                continue
            if len(row) < 2:
                raise ValueError(f"{path}, line {n}: expected 'name,group'")
            mapping[row[0].strip()] = row[1].strip()
    unknown = sorted(set(mapping) - set(names))
    if unknown:
        raise ValueError(f"{path}: no marker named {', '.join(unknown[:5])}")
    groups = list(dict.fromkeys(mapping[n] for n in names if n in mapping))
    return np.array([groups.index(mapping[n]) + 1 if n in mapping else 0 for n in names]), groups


@dataclasses.dataclass(frozen=True)
class LabelScores:
    """How the draws of a trace match groups of markers.

    Attributes
    ----------
    ari, purity : (chains, draws) arrays
        Adjusted Rand index and purity of each draw's segmentation against the groups
        (markers in no group left out).
    own_stick : dict
        Per group, the fraction of draws in which it has at least one stick holding only
        its markers.
    shared : dict
        Per group, the fraction of draws in which a stick holds its markers and markers of
        another of ``exclusive`` groups.
    own_by_chain, shared_by_chain : dict
        The same per chain, a (chains,) array per group: where chains settle in different
        trees, which of them gives a group its own stick (with the chains' log joints,
        ``trace.sample_stats["lp"]``, it shows which tree the chains that fit best hold).
    """

    groups: tuple
    ari: np.ndarray
    purity: np.ndarray
    own_stick: dict
    shared: dict
    own_by_chain: dict = dataclasses.field(default_factory=dict)
    shared_by_chain: dict = dataclasses.field(default_factory=dict)

    def summary(self) -> str:
        q = np.quantile
        lines = [f"adjusted Rand index: median {np.median(self.ari):.3f} "
                 f"(90% {q(self.ari, 0.05):.3f} to {q(self.ari, 0.95):.3f}); purity: median "
                 f"{np.median(self.purity):.3f}",
                 "group            a stick of its own   shares a stick with another"]
        for g in self.groups:
            shared = f"{self.shared[g]:.3f}" if g in self.shared else "-"
            lines.append(f"  {g:16s} {self.own_stick[g]:8.3f}   {shared:>20s}")
        return "\n".join(lines)

    def chain_summary(self, lp=None, groups=None) -> str:
        """One line per chain: the fraction of its draws in which each of ``groups``
        (default: the ``exclusive`` ones, else all) has a stick of its own / shares one,
        after the chain's mean log joint when ``lp`` (chains, draws) is given."""
        groups = tuple(groups or self.shared_by_chain or self.groups)
        lines = []
        for c in range(self.ari.shape[0]):
            head = f"chain {c}" + ("" if lp is None else
                                   f" (mean log joint {np.mean(np.asarray(lp)[c]):.1f})")
            cells = [f"{g} {self.own_by_chain[g][c]:.0%}"
                     + (f"/{self.shared_by_chain[g][c]:.0%}" if g in self.shared_by_chain
                        else "") for g in groups]
            lines.append(f"{head}: own/shared " + ", ".join(cells))
        return "\n".join(lines)


def label_scores(trace, labels, groups=None, exclusive=None) -> LabelScores:
    """The posterior distribution of how the sticks match ``labels`` (one group index per
    marker, 1-based, 0 for markers in no group): the ARI and purity of every draw, and per
    group how often it has a stick of its own, and (for the groups named in ``exclusive``,
    e.g. the four limbs) how often one of its sticks also holds another such group's
    markers. ``groups`` names the groups (default ``"1"``, ``"2"``, ...)."""
    labels = np.asarray(labels, dtype=np.int64)
    if labels.shape != (trace.data.n_markers,):
        raise ValueError(f"labels must have one entry per marker ({trace.data.n_markers}), "
                         f"got shape {labels.shape}")
    present = [int(g) for g in np.unique(labels) if g > 0]
    if not present:
        raise ValueError("no marker has a group")
    if groups is None:
        groups = tuple(str(g) for g in range(1, max(present) + 1))
    groups = tuple(groups)
    names = {g: groups[g - 1] for g in present}
    exclusive = set(exclusive or ()) & set(names.values())
    keep = labels > 0
    ind = trace.posterior["indicators"]  # (C, D, I)
    C, D = ind.shape[:2]
    ari, pur = np.zeros((C, D)), np.zeros((C, D))
    own = {g: np.zeros(C, dtype=np.int64) for g in names.values()}
    shared = {g: np.zeros(C, dtype=np.int64) for g in names.values() if g in exclusive}
    for c in range(C):
        for d in range(D):
            seg = ind[c, d]
            ari[c, d] = adjusted_rand_index(labels[keep], seg[keep])
            pur[c, d] = purity(seg[keep], labels[keep])
            with_own = set()
            for k in np.unique(seg):
                held = set(labels[seg == k].tolist())
                if len(held) == 1 and (g := held.pop()) > 0:
                    with_own.add(names[g])
            for name in with_own:
                own[name][c] += 1
            for g, name in names.items():
                if name not in shared:
                    continue
                others = {names[h] for k in np.unique(seg[labels == g])
                          for h in set(labels[seg == k].tolist()) if h > 0 and h != g}
                shared[name][c] += bool(others & exclusive)
    n = C * D
    return LabelScores(tuple(names.values()), ari, pur,
                       {g: int(v.sum()) / n for g, v in own.items()},
                       {g: int(v.sum()) / n for g, v in shared.items()},
                       {g: v / D for g, v in own.items()}, {g: v / D for g, v in shared.items()})
