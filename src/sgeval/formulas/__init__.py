"""Pure, vectorised NumPy functions, one per equation of the paper.

=========  ===========================================  ==============================
Equation   Function                                     Module
=========  ===========================================  ==============================
1          :func:`magnitude`                            :mod:`sgeval.formulas.base`
2          :func:`action_mean`                          base
3          :func:`habituation_step`, :func:`habituation`  base
4          :func:`predictability`                       base
5          :func:`prediction_error`                     base
7          :func:`time_variation`                       base
8          :func:`no_change_count_step`                 base
9          :func:`integrate`                            base
10         :func:`evaluation_mean_step`, :func:`evaluation_mean`  base
11         :func:`reward`                               base
12         :func:`average_prediction_error`             :mod:`sgeval.formulas.proposed`
13         :func:`prediction_error_change`              proposed
14         :func:`curiosity`                            proposed
15         :func:`fear`                                 proposed
16         :func:`predictability_from_curiosity_fear`   proposed
17         :func:`curiosity_prototype`                  :mod:`sgeval.formulas.prototype`
18         :func:`fear_prototype`                       prototype
=========  ===========================================  ==============================

Eq. 6 is the predictor itself (:mod:`sgeval.predictors`).
"""

from sgeval.formulas.base import (
    action_mean,
    evaluation_mean,
    evaluation_mean_step,
    habituation,
    habituation_step,
    integrate,
    magnitude,
    no_change_count_step,
    predictability,
    prediction_error,
    reward,
    time_variation,
)
from sgeval.formulas.proposed import (
    average_prediction_error,
    curiosity,
    error_weights,
    fear,
    predictability_from_curiosity_fear,
    prediction_error_change,
)
from sgeval.formulas.prototype import curiosity_prototype, fear_prototype

__all__ = [
    "action_mean",
    "average_prediction_error",
    "curiosity",
    "curiosity_prototype",
    "error_weights",
    "evaluation_mean",
    "evaluation_mean_step",
    "fear",
    "fear_prototype",
    "habituation",
    "habituation_step",
    "integrate",
    "magnitude",
    "no_change_count_step",
    "predictability",
    "predictability_from_curiosity_fear",
    "prediction_error",
    "prediction_error_change",
    "reward",
    "time_variation",
]
