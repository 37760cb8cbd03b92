"""The engine knows models through protocols: each model is what it says it is, and a move
that needs a capability a model lacks says so."""

import numpy as np
import pytest

from bnptree import GaussianTreeModel, StickFigureModel, moves
from bnptree.engine import (
    Flippable,
    LaunchRefinable,
    LaunchVariants,
    Observations,
    Reattachable,
    Skeletal,
    SplitMergeable,
    TreeModel,
    VectorParameters,
    structure_moves,
)

CAPABILITIES = (SplitMergeable, LaunchVariants, LaunchRefinable, Reattachable, Flippable,
                VectorParameters, Skeletal)


def _toy():
    import importlib.util
    import os

    path = os.path.join(os.path.dirname(__file__), "..", "examples", "toy_model.py")
    spec = importlib.util.spec_from_file_location("toy_model", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ToyTreeModel()


def test_each_model_implements_its_protocols():
    stick, gauss, toy = StickFigureModel.paper(), GaussianTreeModel(), _toy()
    assert all(isinstance(m, TreeModel) for m in (stick, gauss, toy))
    assert all(isinstance(stick, p) for p in CAPABILITIES)
    assert [isinstance(gauss, p) for p in CAPABILITIES] == [True, False, False, True, False,
                                                            False, False]
    assert not any(isinstance(toy, p) for p in CAPABILITIES)
    assert not isinstance(object(), TreeModel)


def test_structure_moves_follow_the_capabilities():
    def names(model):
        return [type(m).__name__ for m in structure_moves(model)]

    assert names(StickFigureModel.paper()) == ["GibbsIndicators", "SplitMerge", "Sometimes",
                                         "SubtreeMove", "ChainReversal"]
    assert names(GaussianTreeModel()) == ["GibbsIndicators", "SplitMerge", "Sometimes",
                                          "SubtreeMove"]
    assert names(_toy()) == ["GibbsIndicators"]


def test_a_move_that_needs_a_capability_says_so():
    toy = _toy()
    state, data = toy.sample_prior(6, 1, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    with pytest.raises(ValueError, match="split-merge needs .*SplitMergeable.*ToyTreeModel"):
        moves.SplitMerge().step(state, toy, data, rng)
    with pytest.raises(ValueError, match="split-merge-neighbour needs .*SplitMergeable"):
        moves.NeighbourSplitMerge().step(state, toy, data, rng)
    with pytest.raises(ValueError, match="subtree needs .*Reattachable"):
        moves.SubtreeMove().step(state, toy, data, rng)
    # chain reversal leaves a model that cannot flip unchanged
    same, info = moves.ChainReversal().step(state, toy, data, rng)
    assert same is state and info.counts["reversal"] == (0, 0)
    assert isinstance(data, Observations)


def test_sample_rejects_what_is_not_a_model_or_data():
    import bnptree

    model = StickFigureModel.paper()
    _, data = model.sample_prior(4, 3, np.random.default_rng(0))
    with pytest.raises(ValueError, match="does not implement the TreeModel protocol"):
        bnptree.sample(object(), data, draws=1, chains=1, progress=False)
    with pytest.raises(ValueError, match="data must be MarkerData"):
        bnptree.sample(model, np.zeros((4, 3, 2)), draws=1, chains=1, progress=False)


def test_trace_names_the_coordinate_dimension_after_the_data():
    import bnptree

    model = StickFigureModel.paper()
    _, data = model.sample_prior(5, 3, np.random.default_rng(0))
    trace = bnptree.sample(model, data, kernel=bnptree.parameter_kernel(model), draws=2,
                           tune=0, chains=1, seed=0, progress=False)
    groups = trace.to_xarray(nodes=True)
    assert groups["posterior"]["node_T"].dims[-1] == "xy"
    assert groups["observed_data"]["positions"].dims == ("marker", "frame", "xy")


@pytest.mark.parametrize("make", [StickFigureModel, "3d"])
def test_blocks_are_declared_once_per_model_and_survive_pickling(make):
    import pickle

    from bnptree import StickFigure3DModel

    model = StickFigure3DModel() if make == "3d" else make()
    first = model.blocks()
    first.pop("T")  # the caller's copy
    second = model.blocks()
    assert "T" in second and second["y"] is first["y"]
    other = pickle.loads(pickle.dumps(model))
    assert other.blocks()["T"].update.args == (other,)  # bound to the copy, not the original
    assert type(model)().blocks()["T"] is not second["T"]
