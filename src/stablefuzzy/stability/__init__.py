"""Stability certificates of the fuzzy laws: eq. (12) for the fuzzy SMC, eq. (14) for the fuzzy PD / P(I+D).

:func:`certify` is the entry point: it accepts what is simulated (a
:class:`~stablefuzzy.controllers.steer.SteerController`) or its law, and picks the condition from the law.
"""

from __future__ import annotations

from typing import Any, cast

from stablefuzzy.controllers.laws import ClosedFormLaw, FuzzyPDLaw, FuzzySMCLaw, SteerLaw, SwitchingLaw
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.errors import ParameterError
from stablefuzzy.stability.certificate import Certificate, Condition, FrozenDict, Verdict
from stablefuzzy.stability.continuous import certify_fpd, certify_fsmc, enclose, margin_1d, margin_2d
from stablefuzzy.stability.sampled import SampledCertificate, certify_sampled
from stablefuzzy.stability.trajectory import lyapunov_rate_positive_fraction, region_fraction, samples_outside_layer

__all__ = [
    "Certificate",
    "Condition",
    "FrozenDict",
    "SampledCertificate",
    "Verdict",
    "certify",
    "certify_fpd",
    "certify_fsmc",
    "certify_sampled",
    "condition_of",
    "enclose",
    "lyapunov_rate_positive_fraction",
    "margin_1d",
    "margin_2d",
    "region_fraction",
    "samples_outside_layer",
]


def _law(obj: SteerController | SteerLaw) -> SteerLaw:
    return obj.law if isinstance(obj, SteerController) else obj


def condition_of(obj: SteerController | SteerLaw) -> Condition | None:
    """The paper's condition for a controller or law: eq. (12) for a fuzzy SMC, eq. (14) for a 2-input fuzzy
    law, None for the others (the SMC itself, the 3-input fuzzy PID)."""
    law = _law(obj)
    if getattr(law, "system", None) is None:  # a closed-form law (or no law at all)
        return None
    return {1: Condition.EQ12, 2: Condition.EQ14}.get(law.n_inputs)


def certify(obj: SteerController | SteerLaw, *, against: SwitchingLaw, **options: Any) -> Certificate:
    """Certify the paper's stability condition of a controller (or law) against the SMC law it must dominate.

    Parameters
    ----------
    obj : SteerController or FuzzySMCLaw or FuzzyPDLaw
        The object that is simulated, or its law.
    against : SwitchingLaw
        The SMC law (eq. (9)).
    **options
        Passed to :func:`certify_fsmc` (``domain`` defaults to the law's input scale N [rad/s]) or
        :func:`certify_fpd` (``domain``, ``origin_tol``, ``box_tol``, ``max_boxes``). ``margin`` (the r ≥ m to
        prove) defaults to the law's ``design_margin``: a certificate proves what the law was designed for.

    Raises
    ------
    TypeError
        A law the paper states no fuzzy stability condition for, or ``against`` not the SMC law.
    """
    if not isinstance(against, ClosedFormLaw) or against.n_inputs != 1:
        raise TypeError(f"certify: against= must be the SMC law (a one-input ClosedFormLaw, eq. (9)), got "
                        f"{type(against).__name__}")
    law = _law(obj)
    condition = condition_of(law)
    if "condition" in options:  # the condition follows from the law; a different one would mislabel the proof
        asked = options.pop("condition")
        if Condition(asked) is not condition:
            raise ParameterError(f"certify: condition = {Condition(asked).value} for a {type(law).__name__}, whose "
                                 f"condition is {condition.value if condition else 'none'} (eq. 12: one input, "
                                 "eq. 14: two inputs); the proof is of the law's own condition")
    if condition is not None:
        options.setdefault("margin", getattr(law, "design_margin", 0.0))
    if condition is Condition.EQ12:
        options.setdefault("domain", law.input_scale)
        return certify_fsmc(against, cast(FuzzySMCLaw, law), **options)
    if condition is Condition.EQ14:
        return certify_fpd(against, cast(FuzzyPDLaw, law), **options)
    inputs = getattr(law, "n_inputs", None)
    what = type(law).__name__ if inputs is None else f"{type(law).__name__} with {inputs} input(s)"
    raise TypeError(f"certify: no fuzzy stability condition (eq. 12 / 14) for a {what}; it certifies a "
                    "SteerController (or its law) with a FuzzySMCLaw or a two-input FuzzyPDLaw")
