"""BVH (Biovision hierarchy) motion capture: parsing, forward kinematics, virtual markers
along the bones and an orthographic projection (the paper's walking man, section 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.markers import MarkerData
from .recording import check_view, side_view
from .registry import reader

__all__ = ["BVH", "load_bvh", "read_bvh", "virtual_markers"]

AXES = {"X": 0, "Y": 1, "Z": 2}


@dataclass(frozen=True)
class BVH:
    """A parsed BVH file.

    ``names[j]`` is joint j (end sites are named ``<parent>_end``), ``parents[j]`` its parent
    (-1 for the root), ``offsets`` (J, 3) the offsets from the parent, ``channels[j]`` the
    channel names of joint j (none for end sites), ``motion`` (F, C) the channel values per
    frame, ``frame_time`` in seconds.
    """

    names: tuple
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple
    motion: np.ndarray
    frame_time: float

    @property
    def n_frames(self) -> int:
        return self.motion.shape[0]

    def positions(self, frames=None) -> np.ndarray:
        """World positions (F, J, 3) of every joint and end site: forward kinematics.

        Each joint's local transform is its offset (plus the root's position channels)
        followed by its rotation channels in the order listed (intrinsic, degrees), so a
        joint's world transform is its parent's times that local transform.
        """
        return self.transforms(frames)[0]

    def transforms(self, frames=None) -> tuple[np.ndarray, np.ndarray]:
        """World positions (F, J, 3) and rotations (F, J, 3, 3) of every joint.

        The bone from joint p to its child j is carried by p's rotation: the child sits at
        ``pos[p] + rot[p] @ offsets[j]``, so anything fixed in p's frame moves rigidly with
        that bone.
        """
        motion = self.motion if frames is None else self.motion[np.asarray(frames)]
        F, J = motion.shape[0], len(self.names)
        rot = np.zeros((F, J, 3, 3))
        pos = np.zeros((F, J, 3))
        col = 0
        for j in range(J):
            R = np.broadcast_to(np.eye(3), (F, 3, 3)).copy()
            t = np.broadcast_to(self.offsets[j], (F, 3)).copy()
            for ch in self.channels[j]:
                v = motion[:, col]
                col += 1
                axis = AXES[ch[0].upper()]
                if ch.lower().endswith("position"):
                    t[:, axis] += v
                else:
                    R = R @ _axis_rotation(axis, np.radians(v))
            p = self.parents[j]
            if p < 0:
                rot[:, j], pos[:, j] = R, t
            else:
                rot[:, j] = rot[:, p] @ R
                pos[:, j] = pos[:, p] + np.einsum("fab,fb->fa", rot[:, p], t)
        return pos, rot


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def read_bvh(path) -> BVH:
    """Parse a BVH file; raises ValueError naming the problem for a malformed file."""
    with open(path) as fh:
        text = fh.read()
    tokens = text.split()
    if not tokens or tokens[0] != "HIERARCHY":
        raise ValueError(f"{path}: not a BVH file (it must start with HIERARCHY)")
    names, parents, offsets, channels = [], [], [], []
    stack = []
    pos = 1
    pending = None

    def need(n):
        if pos + n > len(tokens):
            raise ValueError(f"{path}: truncated file (the hierarchy ends early)")

    while pos < len(tokens) and tokens[pos] != "MOTION":
        tok = tokens[pos]
        if tok in ("ROOT", "JOINT"):
            need(2)
            pending = tokens[pos + 1]
            pos += 2
        elif tok == "End":
            need(2)
            pending = f"{names[stack[-1]]}_end" if stack else "end"
            pos += 2
        elif tok == "{":
            if pending is None:
                raise ValueError(f"{path}: '{{' without a joint name")
            names.append(pending)
            parents.append(stack[-1] if stack else -1)
            offsets.append(np.zeros(3))
            channels.append(())
            stack.append(len(names) - 1)
            pending = None
            pos += 1
        elif tok == "}":
            if not stack:
                raise ValueError(f"{path}: unbalanced braces in the hierarchy")
            stack.pop()
            pos += 1
        elif tok == "OFFSET":
            need(4)
            try:
                offsets[stack[-1]] = np.array([float(v) for v in tokens[pos + 1: pos + 4]])
            except (ValueError, IndexError):
                raise ValueError(f"{path}: bad OFFSET near token {pos}") from None
            pos += 4
        elif tok == "CHANNELS":
            need(2)
            n = int(tokens[pos + 1])
            need(2 + n)
            chans = tuple(tokens[pos + 2: pos + 2 + n])
            for ch in chans:
                if ch[0].upper() not in AXES or not ch.lower().endswith(("position", "rotation")):
                    raise ValueError(f"{path}: unknown channel {ch!r}")
            channels[stack[-1]] = chans
            pos += 2 + n
        else:
            raise ValueError(f"{path}: unexpected token {tok!r} in the hierarchy")
    if stack:
        raise ValueError(f"{path}: truncated file (unbalanced braces in the hierarchy)")
    if not names:
        raise ValueError(f"{path}: the hierarchy has no joints")
    if pos >= len(tokens):
        raise ValueError(f"{path}: truncated file (no MOTION section)")
    try:
        if tokens[pos + 1] != "Frames:" or tokens[pos + 3:pos + 5] != ["Frame", "Time:"]:
            raise IndexError
        n_frames = int(tokens[pos + 2])
        frame_time = float(tokens[pos + 5])
    except (IndexError, ValueError):
        raise ValueError(f"{path}: the MOTION section needs 'Frames: N' and "
                         "'Frame Time: T'") from None
    if n_frames < 1:
        raise ValueError(f"{path}: the file has no frames")
    n_channels = sum(len(c) for c in channels)
    lines = text[text.index("Frame Time:"):].splitlines()[1:]
    rows = [ln.split() for ln in lines if ln.strip()]
    if len(rows) < n_frames:
        raise ValueError(f"{path}: truncated file ({len(rows)} of {n_frames} frames)")
    for f, row in enumerate(rows[:n_frames]):
        if len(row) != n_channels:
            raise ValueError(f"{path}: frame {f} has {len(row)} values; the hierarchy has "
                             f"{n_channels} channels")
    motion = np.array(rows[:n_frames], dtype=float)
    return BVH(tuple(names), np.array(parents), np.array(offsets), tuple(channels), motion,
               frame_time)


def _view_axes(view, pos: np.ndarray, up: int) -> np.ndarray:
    """The 2 x 3 orthographic projection of ``view``: 'side' (the direction of travel is
    horizontal), 'front' (perpendicular to it), a given 2 x 3 matrix, or None for '3d'."""
    view = check_view(view, ("side", "front", "3d"))
    if not isinstance(view, str):
        return view
    if view == "3d":
        return None
    ground = [a for a in range(3) if a != up]
    travel = pos[-1, 0, ground] - pos[0, 0, ground]
    if np.linalg.norm(travel) < 1e-9:
        travel = np.array([1.0, 0.0])
    return side_view(travel / np.linalg.norm(travel), up, front=view == "front")


# markers per bone like the CMU optical set (41 markers: 7 per arm incl. the finger, 7 per leg
# incl. heel and toe, 4 on the pelvis, 4 on the head, 5 on the torso; one torso marker fewer
# here), keyed by the bone names of the CMU skeleton's BVH files
CMU_LAYOUT = {
    "LHipJoint": 2, "RHipJoint": 2,
    "LeftUpLeg": 2, "LeftLeg": 2, "LeftFoot": 2, "LeftToeBase": 1,
    "RightUpLeg": 2, "RightLeg": 2, "RightFoot": 2, "RightToeBase": 1,
    "LowerBack": 1, "Spine": 1, "LeftShoulder": 1, "RightShoulder": 1,
    "Neck1": 1, "Head": 3,
    "LeftArm": 3, "LeftForeArm": 3, "LeftFingerBase": 1,
    "RightArm": 3, "RightForeArm": 3, "RightFingerBase": 1,
}
LAYOUTS = ("length", "cmu")


def _bone_names(bvh, bones):
    """A bone is named by the joint it starts at (the BVH convention), "start>end" when that
    joint starts several of ``bones``."""
    starts = bvh.parents[bones]
    return [bvh.names[a] if np.count_nonzero(starts == a) == 1
            else f"{bvh.names[a]}>{bvh.names[j]}" for a, j in zip(starts, bones, strict=True)]


def _allocate(bvh, n_markers, min_bone, layout):
    """(bones, names, markers per bone) for ``layout``: 'length' spreads ``n_markers`` over
    the bones longer than ``min_bone`` times the longest, in proportion to length (at least
    one each); 'cmu' or a dict {bone name: count} places the given counts."""
    child = np.flatnonzero(bvh.parents >= 0)
    length = np.linalg.norm(bvh.offsets[child], axis=1)
    if isinstance(layout, str) and layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {LAYOUTS} or a dict, got {layout!r}")
    if layout == "length":
        bones = child[length >= min_bone * length.max()]
        blen = np.linalg.norm(bvh.offsets[bones], axis=1)
        if n_markers < bones.size:
            raise ValueError(f"n_markers must be at least the number of bones ({bones.size})")
        counts = np.maximum(1, np.floor(n_markers * blen / blen.sum())).astype(int)
        while counts.sum() < n_markers:  # largest remainders first
            counts[np.argmax(n_markers * blen / blen.sum() - counts)] += 1
        while counts.sum() > n_markers:
            counts[np.argmax(np.where(counts > 1, counts, 0))] -= 1
        return bones, _bone_names(bvh, bones), counts
    if layout == "cmu":
        layout = CMU_LAYOUT
    if not isinstance(layout, dict) or not layout:
        raise ValueError(f"layout must be one of {LAYOUTS} or a non-empty dict, got {layout!r}")
    bones = child[length > 0]
    names = _bone_names(bvh, bones)
    unknown = sorted(set(layout) - set(names))
    if unknown:
        raise ValueError(f"layout names bones this file does not have: {unknown} "
                         f"(its bones: {names})")
    counts = [layout.get(n, 0) for n in names]
    if any(not isinstance(c, int | np.integer) or c < 0 for c in counts) or sum(counts) < 1:
        raise ValueError("layout counts must be non-negative integers, at least one positive")
    keep = np.flatnonzero(np.array(counts) > 0)
    return bones[keep], [names[k] for k in keep], np.array(counts)[keep]


def virtual_markers(bvh: BVH, frames, *, n_markers: int = 40, min_bone: float = 0.1,
                    marker_offset: float = 0.05, seed: int = 0, layout="length"):
    """3-D virtual optical markers (I, F, 3) on the bones, their bone labels and names.

    A bone (joint p to its child j) carries its markers at fixed points of p's frame: at
    fractions (n + 1/2) / m along ``offsets[j]``, displaced across it by normal offsets of
    sd ``marker_offset`` times the mean bone length (drawn once from ``seed``). They move
    rigidly with the bone, as markers taped to a body segment do. Arguments as
    :func:`load_bvh`.
    """
    pos, rot = bvh.transforms(frames)
    return _place_markers(bvh, pos, rot, n_markers, min_bone, marker_offset, seed, layout)


def _place_markers(bvh, pos, rot, n_markers, min_bone, marker_offset, seed, layout):
    """:func:`virtual_markers` given the joints' world positions and rotations."""
    bones, bone_names, counts = _allocate(bvh, n_markers, min_bone, layout)
    blen = np.linalg.norm(bvh.offsets[bones], axis=1)
    rng = np.random.default_rng(seed)
    sd = marker_offset * blen.mean()
    raw3, labels, names = [], [], []
    for b, (j, m) in enumerate(zip(bones, counts, strict=True)):
        p = bvh.parents[j]
        off = bvh.offsets[j]
        u = off / np.linalg.norm(off)
        # two fixed directions across the bone, in the parent joint's frame
        ref = np.array([0.0, 1.0, 0.0]) if abs(u[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        v = np.cross(u, ref)
        v /= np.linalg.norm(v)
        w = np.cross(u, v)
        for n in range(m):
            dv, dw = rng.normal(0.0, sd, 2)
            local = (n + 0.5) / m * off + dv * v + dw * w
            raw3.append(pos[:, p] + np.einsum("fab,b->fa", rot[:, p], local))
            labels.append(b + 1)
            names.append(f"{bone_names[b]}-{n}")
    return np.stack(raw3), np.array(labels), names


@reader("bvh", (".bvh",), "BVH motion capture, with virtual markers on the bones")
def load_bvh(path, *, n_markers: int = 40, n_frames: int | None = 35, start: int = 1,
             stop: int | None = None, view="side", up: str = "Y", min_bone: float = 0.1,
             marker_offset: float = 0.05, seed: int = 0, normalize: bool = True,
             centre: str = "frame", scale: float | str = "auto", layout="length"):
    """A BVH recording as :class:`~bnptree.MarkerData` with virtual markers on its bones.

    Forward kinematics gives every joint's 3-D position; each bone (a joint to its child,
    bones shorter than ``min_bone`` times the longest left out) carries markers in proportion
    to its length (at least one), spread evenly along it with small fixed offsets
    (``marker_offset`` times the mean bone length, in the bone's frame, so they move with it),
    like optical markers; a marker is named ``<bone>-<n>``, a bone by the joint it starts at
    (``Spine1>Neck`` where a joint starts several). Frames ``start`` to ``stop`` (the CMU
    files' frame 0 is a T-pose) are subsampled evenly to ``n_frames`` (None keeps them all);
    ``view`` projects orthographically ('side' by default, as the paper's walking man;
    ``"3d"`` keeps the markers in 3-D, for the 3-D model).
    ``labels`` is the bone (1-based, in ``names`` order) each marker sits on. ``centre`` and
    ``scale`` are passed to ``MarkerData.from_raw`` (default: each frame centred, as the
    paper does for its walking man; ``scale="auto"`` gives the centred cloud radius 1).

    ``layout`` chooses how many markers each bone carries: ``"length"`` (``n_markers`` in
    proportion to bone length), ``"cmu"`` (the CMU optical marker set's counts per body part,
    :data:`CMU_LAYOUT`: 40 markers, 7 on each arm; ``n_markers`` and ``min_bone`` are then
    not used) or a dict {bone name: count}.
    """
    bvh = read_bvh(path)
    if up.upper() not in AXES:
        raise ValueError(f"up must be X, Y or Z, got {up!r}")
    stop = bvh.n_frames if stop is None else int(stop)
    if not 0 <= start < stop <= bvh.n_frames:
        raise ValueError(f"need 0 <= start < stop <= {bvh.n_frames}, got {start}, {stop}")
    frames = np.arange(start, stop)
    if n_frames is not None:
        if n_frames < 2 or n_frames > frames.size:
            raise ValueError(f"n_frames must be between 2 and {frames.size}, got {n_frames}")
        frames = frames[np.round(np.linspace(0, frames.size - 1, n_frames)).astype(int)]
    pos, rot = bvh.transforms(frames)
    raw3, labels, names = _place_markers(bvh, pos, rot, n_markers, min_bone, marker_offset,
                                         seed, layout)
    P = _view_axes(view, pos, AXES[up.upper()])
    raw = raw3 if P is None else np.einsum("ab,ifb->ifa", P, raw3)
    rate = 1.0 / bvh.frame_time if bvh.frame_time > 0 else None
    if normalize:
        return MarkerData.from_raw(raw, names=names, labels=labels, frame_rate=rate,
                                   centre=centre, scale=scale)
    return MarkerData(raw, names=names, labels=labels, frame_rate=rate)
