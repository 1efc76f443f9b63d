"""The logistic-regression solvers: one skeleton, two inner solves.

* `logistic`: the API (`fit_logistic_batched`, `predict_proba`, `class_weights`,
  the scikit-learn reference) and the rule that sends each concept to a path;
* `skeleton`: what both Newton paths share: the objective, the constants, the
  start, the step along the ray and its Armijo test;
* `newton`: the direct Newton solve (compiled, numba: scalar loops, one concept
  after another), cached user-wide by `solver_cache`;
* `newton_cg`: the truncated Newton (Newton-CG) solve, vectorised numpy across
  the concepts of a call.
"""
