"""Checks of correctness that users can run on their own models and moves, and scores.

- :func:`batch_means_se`: Monte Carlo standard error of a chain's mean (batch means);
- :func:`geweke_test`: the joint-distribution test of a move (docs/model.md section 9), and
  :func:`geweke_forward`, its forward draws, to share between tests of one joint;
- :func:`emcee_crosscheck`: a move schedule against emcee on a fixed tree;
- :func:`adjusted_rand_index`, :func:`purity`: a segmentation against labels;
- :func:`label_scores`, :func:`body_parts`: a trace against groups of markers;
- :func:`group_rigidity`: how far each group of markers is from moving rigidly.
"""

from .crosscheck import CrossCheckResult, emcee_crosscheck
from .geweke import GewekeForward, GewekeResult, batch_means_se, geweke_forward, geweke_test
from .labels import BODY_PARTS, LIMBS, LabelScores, body_parts, label_scores, read_groups
from .rigidity import GroupRigidity, group_rigidity
from .scores import adjusted_rand_index, purity

__all__ = [
    "BODY_PARTS",
    "LIMBS",
    "GroupRigidity",
    "LabelScores",
    "body_parts",
    "label_scores",
    "read_groups",
    "CrossCheckResult",
    "GewekeForward",
    "GewekeResult",
    "adjusted_rand_index",
    "batch_means_se",
    "emcee_crosscheck",
    "geweke_forward",
    "geweke_test",
    "group_rigidity",
    "purity",
]
