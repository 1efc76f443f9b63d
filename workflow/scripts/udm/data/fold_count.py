"""How many cross-validation folds a dataset's instances can fill. Light on
purpose (no pandas): the workflow checks cv.n_folds at DAG parse time."""

from __future__ import annotations

from udm.core.errors import InputError

# a fold's test instances must be able to hold a positive and a negative of a concept
MIN_TEST_INSTANCES = 2


def max_folds(n_instances: int) -> int:
    """The most folds that leave every fold at least MIN_TEST_INSTANCES test
    instances: `assign_folds` deals instances round-robin, so fold sizes differ
    by at most one and the smallest holds n_instances // n_folds."""
    return n_instances // MIN_TEST_INSTANCES


def check_n_folds(n_folds: int, n_instances: int, what: str) -> None:
    """cv.n_folds against a dataset's instance count, before any training: with
    fewer than two test instances in a fold no (concept, fold) has both test
    positives and negatives, and evaluation would have nothing to score."""
    if n_folds < 2:
        raise InputError(None, f"cv.n_folds must be at least 2, got {n_folds}")
    largest = max_folds(n_instances)
    if n_folds > largest:
        fix = f"the largest workable value is {largest}" if largest >= 2 else "the dataset needs at least 4 instances"
        raise InputError(
            None,
            f"cv.n_folds={n_folds} is too large for {what} ({n_instances} instances): some folds would hold fewer "
            f"than {MIN_TEST_INSTANCES} test instances, so no concept could have test positives and negatives "
            f"there; {fix}",
            "cv.n_folds",
        )
