"""What a stability check returns: an immutable :class:`Certificate` with enum verdict and condition."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NoReturn

from stablefuzzy.stability.region import PolytopeRegion

__all__ = ["Certificate", "Condition", "FrozenDict", "Verdict"]


class Verdict(StrEnum):
    """Outcome of a certificate."""

    HOLDS = "holds"
    VIOLATED = "violated"  #: a witness: a point where the condition fails (eq. (12)/(14))
    SMALL_SIGNAL_UNSTABLE = "small_signal_unstable"  #: Theorem S: the friction-free loop linearised at s̄ = 0 is
    #: unstable at a plant point (its witness) — a small-signal cycle that dry friction may quench or not
    UNDECIDED = "undecided"


class Condition(StrEnum):
    """The stability condition a certificate checks."""

    EQ12 = "eq12"  #: |τ_smc(s̄)| ≤ |τ_fsmc(s̄)| for all s̄ (fuzzy SMC)
    EQ14 = "eq14"  #: |τ_smc(ŝ)| ≤ |τ_fpd(ê̇, ê)| on the state box (fuzzy PD / P(I+D))


class FrozenDict(dict[str, Any]):
    """A read-only dict (JSON-serialisable and picklable, unlike ``types.MappingProxyType``)."""

    def _read_only(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise TypeError("this mapping is read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _read_only

    def __reduce__(self) -> tuple[type, tuple[dict[str, Any]]]:
        return (FrozenDict, (dict(self),))

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items(), key=repr)))


@dataclass(frozen=True, slots=True)
class Certificate:
    """The verdict of a stability check.

    Attributes
    ----------
    condition : Condition
        ``Condition.EQ12`` (fuzzy SMC) or ``Condition.EQ14`` (fuzzy PD / P(I+D)).
    verdict : Verdict
        ``Verdict.HOLDS``, ``VIOLATED`` or ``UNDECIDED`` (string enums: they compare equal to ``"holds"`` …).
    min_margin : float
        Smallest relative margin |τ_fuzzy|/|τ_smc| − 1 (signed) found at exactly evaluated points [-].
    worst_point : tuple of float
        Where ``min_margin`` occurs, in the certificate's input coordinates (s̄ [N·m-equivalent sliding
        variable, 1/s·rad] for eq. 12; (ê̇, ê) normalised for eq. 14).
    certified_lower_bound : float
        A proven lower bound of the margin over every certified box [-] (≥ 0 when the verdict is holds).
    witness : tuple of float or None
        A point where the condition fails (verdict violated).
    undecided_box : tuple or None
        The box left undecided when ``box_tol`` stopped the search.
    domain : Mapping
        The domain checked, with the excluded neighbourhood of the origin (read-only).
    method : str
        How the verdict was reached.
    n_boxes : int
        Number of boxes examined.
    actuator_region : Mapping or None
        Where the guarantee survives the actuator's torque limit (read-only; set by the suite's design).
    region : Mapping or None
        The certified region in physical units — the domain checked, intersected with the actuator region, as
        linear constraints on (e [rad], ė [rad/s], ∫e dt [rad·s]) — with the limits and the assumptions the
        continuous-time argument rests on (read-only; set by the suite's design,
        :func:`stablefuzzy.suite.certified_region`).
    """

    condition: Condition
    verdict: Verdict
    min_margin: float
    worst_point: tuple[float, ...]
    certified_lower_bound: float
    witness: tuple[float, ...] | None
    undecided_box: tuple[tuple[float, float], ...] | None
    domain: Mapping[str, Any]
    method: str
    n_boxes: int
    actuator_region: Mapping[str, Any] | None = None
    region: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "condition", Condition(self.condition))
        object.__setattr__(self, "verdict", Verdict(self.verdict))
        object.__setattr__(self, "domain", FrozenDict(self.domain))
        if self.actuator_region is not None:
            object.__setattr__(self, "actuator_region", FrozenDict(self.actuator_region))
        if self.region is not None:
            object.__setattr__(self, "region", FrozenDict(self.region))

    @property
    def holds(self) -> bool:
        """True when the condition is proven on the whole domain."""
        return self.verdict is Verdict.HOLDS

    def scaled(self, factor: float, *, margin: float) -> Certificate:
        """The certificate of the same law with its output scaled by ``factor`` > 0, now proving r ≥ ``margin``.

        For eq. (12)/(14) r = sign(s̄)·G·u/|τ_smc| − 1, and every box's bound is G times a bound of the
        normalised system's centroid over |τ_smc|'s range: with G → f·G each point's r and each box's bound map
        to f·(1 + r) − 1 exactly (the enclosures, the boxes and their decisions do not depend on G). The boxes
        of this certificate, each with its bound ≥ L, therefore prove the scaled law's r ≥ f·(1 + L) − 1, up to
        the few roundings of one division (relative 10⁻¹⁵); the caller's factor must leave room over
        ``margin`` for those (:func:`stablefuzzy.synthesis.prove_margin` overshoots by 10⁻⁹).

        Raises
        ------
        ValueError
            The certificate does not hold, or f·(1 + L) − 1 < ``margin``.
        """
        lifted = factor * (1.0 + self.certified_lower_bound) - 1.0
        if not (self.holds and factor > 0 and lifted >= margin):
            raise ValueError(f"Certificate.scaled: a {self.verdict.value} certificate with proven bound "
                             f"{self.certified_lower_bound!r} scaled by {factor!r} does not prove r ≥ {margin!r}")
        return dataclasses.replace(
            self, min_margin=factor * (1.0 + self.min_margin) - 1.0, certified_lower_bound=lifted,
            domain={**self.domain, "margin": margin},
            method=f"{self.method}; the law's output scale ×{factor:.12g} from the certificate of r ≥ "
                   f"{self.domain.get('margin', 0.0):g} (each box's bound maps to f·(1 + r) − 1)")

    def typed_region(self) -> PolytopeRegion | None:
        """The certified region as an object (:mod:`.region`): the polytope of eq. (12)/(14); None without one."""
        return None if self.region is None else PolytopeRegion(self.region)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``certificates.json``)."""
        return {
            "condition": self.condition.value,
            "holds": self.holds,
            "verdict": self.verdict.value,
            "min_margin": self.min_margin,
            "worst_point": list(self.worst_point),
            "certified_lower_bound": self.certified_lower_bound,
            "witness": None if self.witness is None else list(self.witness),
            "undecided_box": None if self.undecided_box is None else [list(b) for b in self.undecided_box],
            "domain": dict(self.domain),
            "method": self.method,
            "n_boxes": self.n_boxes,
            **({} if self.actuator_region is None else {"actuator_region": dict(self.actuator_region)}),
            **({} if self.region is None else {"region": dict(self.region)}),
        }
