"""The tightest design: the narrowest boundary layer (and densest spacing) whose sampled-data certificates hold.

``stablefuzzy synth --tightest`` (issue 11): :func:`tightest_design` bisects Φ, then the spacing, with Theorem S
(:func:`~stablefuzzy.stability.certify_sampled`) as the oracle, designing each candidate with
:func:`~stablefuzzy.suite.design_controllers`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from stablefuzzy._checks import check_positive
from stablefuzzy._constants import SPACING_LAWS
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.stability import SampledCertificate, certify_sampled
from stablefuzzy.suite import DesignSpec, design_controllers

__all__ = ["TightestDesign", "tightest_design"]


@dataclass(frozen=True, slots=True)
class TightestDesign:
    """The narrowest boundary layer (and densest spacing) whose sampled-data certificates hold (Theorem S).

    Attributes
    ----------
    spec : DesignSpec
        The input spec with ``boundary_layer`` Φ* [rad/s] and ``spacing`` found.
    certificates : Mapping
        name → :class:`SampledCertificate` at ``spec`` (all hold).
    not_below : float
        The largest Φ tried where one of them does not hold [rad/s] (Φ* / not_below ≤ 1 + rtol), or the
        lower end of the search when even that holds.
    spacing_not_above : float or None
        The smallest spacing tried (at Φ*) where one does not hold (None: no spacing search or none failed).
    evaluations : int
        Designs certified.
    """

    spec: DesignSpec
    certificates: Mapping[str, SampledCertificate]
    not_below: float
    spacing_not_above: float | None
    evaluations: int


def tightest_design(
    uncertainty: ParameterUncertainty,
    spec: DesignSpec,
    *,
    names: tuple[str, ...] = ("smc", "fsmc"),
    effects: Effects | None = None,
    low: float | None = None,
    rtol: float = 0.02,
    max_spacing: float | None = None,
) -> TightestDesign:
    """Bisect Φ (then the spacing) with the sampled-data certificate as the oracle (issue 11, ``synth --tightest``).

    The oracle at a design is: every controller of ``names`` has a sampled-data certificate that holds at the
    spec's control period (:func:`~stablefuzzy.stability.certify_sampled`; undecided counts as not holding).
    Φ is bisected geometrically on [``low``, spec.boundary_layer] until the two ends are within ``rtol``; then,
    if ``max_spacing`` is given and one of ``names`` depends on the spacing (:data:`SPACING_LAWS`), the spacing
    on [spec.spacing, max_spacing] at the Φ found (denser terms near zero steepen the fuzzy laws at s̄ = 0, so
    the oracle is taken as monotone in both). The spacing of a design of the SMC alone is left as it is.

    Parameters
    ----------
    uncertainty : ParameterUncertainty
        The declared box.
    spec : DesignSpec
        The starting design; its boundary layer must hold.
    names : tuple of str
        Controllers of the suite that must hold (``smc``, ``fsmc``, ``fpd``, ``fpid``).
    effects : Effects, optional
        As for :func:`design_controllers` and the certificate.
    low : float, optional
        Lower end of the search [rad/s]; default Φ/16.
    rtol : float
        Relative width of the final bracket of Φ (and of the spacing) [-].
    max_spacing : float, optional
        Upper end of the spacing search (None: keep the spec's spacing).

    Raises
    ------
    ParameterError
        The starting design does not hold (naming ``design.boundary_layer``).
    """
    check_positive("tightest_design", rtol=rtol)
    count = [0]

    def oracle(candidate: DesignSpec) -> dict[str, SampledCertificate] | None:
        count[0] += 1
        suite = design_controllers(uncertainty, candidate, effects=effects, only=names)
        certs = {n: certify_sampled(suite.controllers[n], uncertainty=uncertainty,  # type: ignore[arg-type]
                                    envelope=candidate.envelope, effects=effects, speed=candidate.speed)
                 for n in names}
        return certs if all(c.holds for c in certs.values()) else None

    best = oracle(spec)
    if best is None:
        raise ParameterError(f"design.boundary_layer = {spec.boundary_layer:g}: the sampled-data certificate of "
                             f"{', '.join(names)} does not hold there at Ts = {spec.control_period:g} s; nothing "
                             "to tighten (widen it, or leave the undecided laws out)")
    spec, best, lo = _bisect(oracle, spec, best, "boundary_layer", spec.boundary_layer / 16 if low is None else low,
                             rtol, downward=True)
    not_above = None
    if max_spacing is not None and max_spacing > spec.spacing and set(names) & set(SPACING_LAWS):
        spec, best, bound = _bisect(oracle, spec, best, "spacing", max_spacing, rtol, downward=False)
        not_above = None if bound == spec.spacing else bound
    return TightestDesign(spec, MappingProxyType(best), lo, not_above, count[0])


def _bisect(oracle, spec: DesignSpec, best, field_name: str, far: float, rtol: float, *, downward: bool):
    """Geometric bisection of one field of ``spec`` between its (holding) value and ``far``.

    Returns the holding spec, its certificates and the nearest value known not to hold (``far`` when it holds).
    """
    def at(value: float) -> DesignSpec:
        change: dict[str, Any] = {field_name: value}
        return dataclasses.replace(spec, **change)

    good = getattr(spec, field_name)
    at_far = oracle(at(far))
    if at_far is not None:
        return at(far), at_far, far
    bad = far
    while max(good, bad) / min(good, bad) > 1.0 + rtol:
        mid = float(np.sqrt(good * bad))
        trial = at(mid)
        certs = oracle(trial)
        if certs is None:
            bad = mid
        else:
            good, best, spec = mid, certs, trial
    return spec, best, bad
