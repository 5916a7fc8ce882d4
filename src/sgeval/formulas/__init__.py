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

# Each module's __all__ is the one list of its equations; the package re-exports them.
from sgeval.formulas import base, proposed
from sgeval.formulas.base import *  # noqa: F403
from sgeval.formulas.proposed import *  # noqa: F403
from sgeval.formulas.prototype import curiosity_prototype, fear_prototype

# The equations only (not the modules' constants such as CURIOSITY_DENOMINATORS).
__all__ = [*base.__all__, *proposed.__all__, "curiosity_prototype", "fear_prototype"]
