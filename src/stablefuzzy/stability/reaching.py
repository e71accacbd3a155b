"""The SMC's reaching condition, eq. (6)-(9), proven for a given switching law over the box and the envelope.

With V = ½ Mω(γ) s̄² (eq. (6); Mω(γ) the steering linkage's inertia) and the steer row of eq. (4),

    V̇ = s̄ Mω ṡ̄ + ½ Ṁω s̄²,      Mω ṡ̄ = need − ρ τ(s̄) − (back-EMF the inverse misses),

where ``need`` is what eq. (8)'s K₁ bounds: the steer row's W ψ + d with computed torque's remainder
(:func:`~stablefuzzy.controllers.gains.smc_gains`, the sum Σ of its terms without the margin δ, plus
|ρ − 1| T̄_ct), and ρ the delivered-to-commanded torque ratio. Outside the boundary layer the law of eq. (9) is
τ = sgn(s̄)(K₁ + K₂|s̄|), so V̇ ≤ −|s̄| m(|s̄|, ρ) with the margin

    m(s, ρ) = ρ (K₁ + K₂ s − ē_emf) − Σ − |ρ − 1| T̄_ct − ½ bound|Ṁω| s      [N·m].

m is affine in s and concave piecewise-affine in ρ, so its least value over Φ ≤ s ≤ s̄_max and ρ ∈ [ρ_min, ρ_max]
is at one of the four corners: :func:`certify_reaching` evaluates them, exactly. ``holds``: m > 0 there, i.e.
V decreases at least as fast as −m |s̄| everywhere outside the layer in the envelope; ``does not hold``: at the
returned corner the bound of the need is not covered — with K₂ = 0 on a vehicle whose Ṁω is large that is where
|s̄| is largest (issue 25). It proves nothing inside the layer (a boundary-layer SMC makes no reaching claim
there; the sampled-data certificate, :mod:`.sampled`, covers what runs).
"""

from __future__ import annotations

from dataclasses import dataclass

from stablefuzzy.controllers.gains import OperatingEnvelope, inertia_rate_bound, smc_gains
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.uncertainty import ParameterUncertainty

__all__ = ["ReachingCertificate", "certify_reaching"]

_NOT_NEED = ("margin δ", "back-EMF mismatch / ρ", "computed-torque bracket T̄_ct", "rho_min", "rho_max")


@dataclass(frozen=True, slots=True)
class ReachingCertificate:
    """The verdict of :func:`certify_reaching` (module docstring).

    Attributes
    ----------
    verdict : str
        ``"holds"`` or ``"does not hold"``.
    margin : float
        The least m(s, ρ) over the region [N·m] (> 0: holds); the proven rate is V̇ ≤ −margin·|s̄|.
    worst_s_bar : float
        |s̄| of the corner where it is least [rad/s].
    worst_rho : float
        ρ of that corner [-].
    region : dict
        Where: Φ ≤ |s̄| ≤ s̄_max [rad/s], |γ| ≤ γ_max [rad], |ω| ≤ ω_max [rad/s], the speed range [m/s].
    mdot_bound : float
        bound |Ṁω| used [kg·m²/s].
    """

    verdict: str
    margin: float
    worst_s_bar: float
    worst_rho: float
    region: dict[str, float]
    mdot_bound: float

    @property
    def holds(self) -> bool:
        """Whether the reaching condition is proven."""
        return self.verdict == "holds"


def certify_reaching(law: SwitchingLaw, uncertainty: ParameterUncertainty, envelope: OperatingEnvelope, *,
                     lambda_: float, computed_torque: bool, effects: Effects | None = None,
                     integral_gain: float = 0.0) -> ReachingCertificate:
    """Prove (or refute) the reaching condition of ``law`` outside its boundary layer (module docstring).

    Parameters as :func:`~stablefuzzy.controllers.gains.smc_gains`; ``law`` carries K₁, K₂ and Φ (e.g. the
    designed one, or one with K₂ forced to 0).
    """
    terms = smc_gains(uncertainty, envelope, lambda_=lambda_, computed_torque=computed_torque, effects=effects,
                      integral_gain=integral_gain).terms
    need = sum(v for k, v in terms.items() if k not in _NOT_NEED)
    bracket, emf = terms["computed-torque bracket T̄_ct"], terms["back-EMF mismatch / ρ"]
    mdot = inertia_rate_bound(uncertainty, envelope)
    phi, top = law.boundary_layer, envelope.s_bar_max(lambda_)
    region = {"s_bar_min": phi, "s_bar_max": top, "steer_angle_max": envelope.steer_angle_max,
              "steer_rate_max": envelope.steer_rate_max, "speed_min": envelope.speed_min,
              "speed_max": envelope.speed_max}
    if top <= phi:  # the envelope never leaves the layer: nothing to prove outside it
        return ReachingCertificate("holds", float("inf"), top, 1.0, region, mdot)

    def margin(s: float, rho: float) -> float:
        return rho * (law.k1 + law.k2 * s - emf) - need - abs(rho - 1.0) * bracket - 0.5 * mdot * s

    corners = [(margin(s, rho), s, rho) for s in (phi, top) for rho in (terms["rho_min"], terms["rho_max"])]
    worst, s_w, rho_w = min(corners)
    return ReachingCertificate("holds" if worst > 0 else "does not hold", worst, s_w, rho_w, region, mdot)
