"""Move registry and combinators: nesting, mixture frequencies, per-move counts."""

import numpy as np
import pytest

import bnptree
from bnptree import Mixture, Repeat, Sequence, Sometimes, StickFigureModel, moves
from bnptree.engine.move import Move, MoveInfo


class Counter(Move):
    def __init__(self, name="counter", accept=True):
        self.name = name
        self.accept = accept

    def step(self, state, model, data, rng):
        return state, MoveInfo.single(self.name, 1, int(self.accept))


@pytest.fixture(scope="module")
def problem():
    model = StickFigureModel.paper()
    state, data = model.sample_prior(5, 3, np.random.default_rng(0))
    return model, state, data


def test_registry_names_and_make():
    names = moves.names()
    for n in ["y", "translations", "rotations", "s_x", "s_yv", "s_T", "s_yh", "growth",
              "impute", "conjugate", "slice"]:
        assert n in names
    assert isinstance(moves.make("rotations"), moves.Rotations)
    assert moves.make("split-merge", n_scans=2).n_scans == 2
    assert moves.make("subtree").name == "subtree"  # the registry name, given once
    assert moves.make("conjugate", block="T").block == "T"
    with pytest.raises(ValueError, match="registered moves: .*rotations"):
        moves.make("no-such-move")
    with pytest.raises(ValueError, match="takes: n_scans, n_proposals, shift_probability"):
        moves.make("split-merge", speed=3)


def test_user_move_registers_and_runs_everywhere(problem):
    model, state, data = problem

    @moves.register("test-user-counter")
    class UserCounter(Counter):
        def __init__(self, tag="u"):
            super().__init__("user-" + tag)

    assert "test-user-counter" in moves.names()
    m = moves.make("test-user-counter", tag="x")
    _, info = Sequence("test-user-counter", m).step(state, model, data,
                                                     np.random.default_rng(0))
    assert info.counts == {"user-u": (1, 1), "user-x": (1, 1)}
    trace = bnptree.sample(model, data, kernel=Sequence(m, "s_x"), draws=5, tune=0, chains=1,
                           seed=1, progress=False)
    assert trace.sample_stats["proposed_user-x"].sum() == 5
    assert np.all(trace.sample_stats["accept_user-x"] == 1)


def test_nesting_and_counts_add_up(problem):
    model, state, data = problem
    k = Sequence(Counter("a"), Repeat(Sequence(Counter("b"), Counter("c", False)), 3),
                 Repeat(Counter("a"), 2))
    _, info = k.step(state, model, data, np.random.default_rng(0))
    assert info.counts == {"a": (3, 3), "b": (3, 3), "c": (3, 0)}
    assert info.acceptance("c") == 0 and np.isnan(info.acceptance("zzz"))
    # combinators are moves: they nest inside each other, and real moves run inside them
    k2 = Mixture([(k, 1.0), (Sequence("s_x", "rotations"), 1.0)])
    st, info2 = Repeat(k2, 4).step(state, model, data, np.random.default_rng(1))
    assert sum(p for p, _ in info2.counts.values()) > 0
    assert isinstance(st, type(state))


def test_mixture_frequencies_match_weights(problem):
    model, state, data = problem
    mix = Mixture([(Counter("a"), 1.0), (Counter("b"), 3.0), (Counter("c"), 0.0)])
    rng = np.random.default_rng(3)
    info = MoveInfo()
    n = 8000
    for _ in range(n):
        _, i = mix.step(state, model, data, rng)
        info = info.merge(i)
    assert "c" not in info.counts
    fa = info.counts["a"][0] / n
    assert abs(fa - 0.25) < 4 * np.sqrt(0.25 * 0.75 / n)
    assert info.counts["a"][0] + info.counts["b"][0] == n


def test_sometimes_runs_its_move_with_its_probability(problem):
    model, state, data = problem
    k = Sometimes(Counter("a"), 0.25)
    rng = np.random.default_rng(4)
    n = 8000
    info = MoveInfo()
    for _ in range(n):
        st, i = k.step(state, model, data, rng)
        assert st is state
        info = info.merge(i)
    assert abs(info.counts["a"][0] / n - 0.25) < 4 * np.sqrt(0.25 * 0.75 / n)
    _, i = Sometimes("s_x", 1.0).step(state, model, data, rng)
    assert i.counts["s_x"][0] > 0
    assert repr(Sometimes(Counter(), 0.5)).startswith("Sometimes(")
    for p in (0.0, -0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="probability"):
            Sometimes(Counter(), p)


def test_move_info_of_named_parts():
    # a move reporting several parts (split-merge: split, merge, ...) under its own name
    info = MoveInfo.of("sm", {"split": (3, 1), "merge": (2, 0)})
    assert dict(info.counts) == {"sm.split": (3, 1), "sm.merge": (2, 0)}
    assert info.merge(MoveInfo.of("sm", {"split": (1, 1)})).counts["sm.split"] == (4, 2)


def test_bad_combinator_arguments():
    with pytest.raises(ValueError, match="not a move"):
        Sequence(42)
    with pytest.raises(ValueError, match="non-negative"):
        Mixture([(Counter(), -1.0), (Counter(), 2.0)])
    with pytest.raises(ValueError, match="not all zero"):
        Mixture([(Counter(), 0.0)])
    with pytest.raises(ValueError, match="pairs"):
        Mixture([Counter()])
    with pytest.raises(ValueError, match="positive integer"):
        Repeat(Counter(), 0)
    with pytest.raises(ValueError, match="at least one"):
        Sequence()
