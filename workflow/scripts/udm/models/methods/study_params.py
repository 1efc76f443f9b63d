"""A method with a study's values of its own parameters (config
`studies.<name>.factors`: `methods.<method>.params.<name>`, see
`udm.core.studies`).

Kept apart from `udm.models.methods.interface`, which the classifier jobs import: a
variant run's parameters reach its jobs through their `methods` param (module,
parameters, source), and the jobs resolve them as any method's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from udm.core.errors import InputError
from udm.core.studies import split_method_param
from udm.models.methods.interface import Method, check_method_params


def with_params(method: Method, changes: Mapping, key: str) -> Method:
    """`method` with `changes` over its config parameters; they must bind to its
    fit's keyword arguments and pass its `check_params` (an InputError naming
    `key` otherwise)."""
    if not changes:
        return method
    if method.logistic:
        raise InputError(None, f"config key '{key}': method '{method.name}' has no parameters of its own")
    params = {**method.params, **changes}
    fit = getattr(method.module, "fit_many", None) or method.module.fit
    check_method_params(method.name, method.module, fit, params, key)
    return dataclasses.replace(method, params=params)


def check_study_params(config: Mapping, methods: Mapping[str, Method]) -> None:
    """At parse time, before any job: every value a selected study gives a
    method's parameter is one the method accepts. Run after `udm.core.plan.Plan`,
    which checks that the factor names the study's method."""
    for name in config["run_studies"]:
        for factor in config["studies"][name]["factors"]:
            if "set" in factor:  # a set names no method parameter (udm.core.studies)
                continue
            method_param = split_method_param(factor["key"])
            if method_param is None:
                continue
            method, param = method_param
            for value in factor["values"]:
                try:
                    with_params(methods[method], {param: value}, f"studies.{name}.factors")
                except InputError as err:
                    raise InputError(None, f"{err.problem} (value {value!r} of {factor['key']})") from err
