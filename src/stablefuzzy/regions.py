"""Where the continuous-time certificates (eq. (12) / (14)) hold, in physical units.

A certificate of eq. (12) or (14) proves the relative margin on the law's input domain: |s̄| ≤ N for the fuzzy
SMC, the normalised box [−1, 1]² for the fuzzy PD / P(I+D). Its guarantee on the steer axis needs three
things more, all stated here (:func:`certified_region`), in e = γ_d − γ [rad], ė = ω_d − ω [rad/s] and
∫e dt [rad·s]:

1. the input domain in physical units: |ė + λe| ≤ N (eq. 12); |ė| ≤ N_s and |λe| ≤ N_s (eq. 14, fuzzy PD);
   |λe| ≤ N_s and |ė + kᵢλ∫e| ≤ N_s (eq. 14, fuzzy P(I+D): its second input, clamped to |kᵢ∫ê| ≤ 1);
2. the actuator: the SMC law being dominated must be deliverable, |τ_smc(s̄)| ≤ τ_cap(ω_max), i.e.
   |s̄| ≤ τ_smc⁻¹(τ_cap) (:func:`actuator_region`, s̄ with the integral for the P(I+D));
3. assumptions the continuous-time argument cannot check: the torque is delivered when commanded (the servo's
   electrical lag L/R and the sampling at Ts are not in eq. (12)/(14): the sampled-data certificate,
   :func:`stablefuzzy.stability.certify_sampled`, models both), the rate governor inactive (|ω| ≤ ω_max, so
   |ė| ≤ ω_max + |ω_d|), and K₁ bounding the terms of eq. (8) over the declared box and envelope.

:func:`stablefuzzy.stability.region_fraction` counts the simulated samples inside such a region.
"""

from __future__ import annotations

from typing import Any

from stablefuzzy.controllers.actuation import SteerMotorInverse
from stablefuzzy.controllers.gains import OperatingEnvelope
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.stability.certificate import Certificate, Condition

__all__ = ["actuator_region", "certified_region"]


def actuator_region(law: SwitchingLaw, actuator: SteerMotorInverse, *, envelope: OperatingEnvelope, lambda_: float,
                    margin: float) -> dict[str, Any]:
    """Where the certificates' guarantee survives the actuator limits, in the (e, ė) plane.

    With the command saturated, the delivered torque is min(|τ_fuzzy|, τ_cap(ω)); since |τ_fuzzy| ≥ |τ_smc|,
    V̇ ≤ 0 is kept wherever |τ_smc(s̄)| ≤ τ_cap(ω), i.e. |ė + λe| ≤ s̄_lim = τ_smc⁻¹(τ_cap). τ_cap is the
    nominal actuator's quasi-static torque at the envelope's largest steer rate (current and voltage limits).
    The requested margin survives on the smaller region (1 + margin)|τ_smc(s̄)| ≤ τ_cap
    (``margin_s_bar_limit_rad_per_s``).
    """
    omega = envelope.steer_rate_max
    cap = float(actuator.torque_capacity(omega))
    top = law.k1 + law.k2 * envelope.s_bar_max(lambda_)
    s_lim = float(law.inverse(cap)) if cap < top else float("inf")
    with_margin = cap / (1.0 + margin)
    m_lim = float(law.inverse(with_margin)) if with_margin < top else float("inf")
    return {
        "torque_capacity_nm": cap,
        "at_steer_rate_rad_per_s": omega,
        "s_bar_limit_rad_per_s": s_lim,
        "margin_s_bar_limit_rad_per_s": m_lim,
        "lambda_per_s": lambda_,
        "region": f"|ė + {lambda_:g}·e| ≤ {s_lim:.4g} rad/s (e [rad], ė [rad/s]) for |ω| ≤ {omega:g} rad/s"
        if s_lim != float("inf") else f"the whole (e, ė) plane for |ω| ≤ {omega:g} rad/s (K₁ ≤ τ_cap)",
    }


def _row(what: str, bound: float, **coefficients: float) -> dict[str, Any]:
    return {"what": what, "coefficients": {k: v for k, v in coefficients.items() if v}, "bound": bound}


def _text(row: dict[str, Any]) -> str:
    sym = {"e": "e", "edot": "ė", "integral_e": "∫e"}
    terms = " + ".join(f"{v:g}·{sym[k]}" if v != 1.0 else sym[k] for k, v in row["coefficients"].items())
    return f"|{terms}| ≤ {row['bound']:.4g}"


def certified_region(certificate: Certificate, law: FuzzySMCLaw | FuzzyPDLaw, *, actuator_limits: dict[str, Any],
                     actuator: SteerMotorInverse, envelope: OperatingEnvelope, lambda_: float,
                     integral_gain: float = 0.0, control_period: float) -> dict[str, Any]:
    """The region where ``certificate`` holds on the steer axis, in physical units (module docstring).

    Parameters
    ----------
    certificate : Certificate
        Of eq. (12) or (14), for ``law`` against ``smc``.
    law : FuzzySMCLaw or FuzzyPDLaw
        The certified law (its input scale N or N_s [rad/s]).
    actuator_limits : dict
        :func:`actuator_region` of the SMC law it dominates.
    actuator : SteerMotorInverse
        The nominal servo inverse (torque capacity, electrical time constant).
    envelope : OperatingEnvelope
        Steer-rate bound ω_max.
    lambda_, integral_gain : float
        λ [1/s] and kᵢ [1/s] (0: no integral) of the surface.
    control_period : float
        Ts [s] (stated next to L/R).

    Returns
    -------
    dict
        ``constraints`` (each ``{"what", "coefficients": {e, edot, integral_e}, "bound"}``: |Σ cᵢ xᵢ| ≤ bound),
        ``excluded`` (the origin neighbourhood the relative margin cannot decide), ``assumed`` (limits),
        ``assumptions`` and ``text``.
    """
    dom = certificate.domain
    ki_lam = integral_gain * lambda_
    if certificate.condition is Condition.EQ12:
        rows = [_row("input domain of eq. (12)", float(dom["s_bar_max"]), e=lambda_, edot=1.0)]
        excluded = f"|ė + {lambda_:g}·e| < {float(dom['s_bar_min']):.3g} rad/s"
    else:
        ns = law.input_scale
        wiring = law.wiring
        halves = [max(abs(v) for v in dom[f"x{j + 1}"]) for j in range(wiring.n_inputs)]
        coefficients = wiring.coefficients(lambda_=lambda_, integral_gain=integral_gain)
        order = sorted(range(wiring.n_inputs), key=lambda j: "e" not in wiring.inputs[j].terms)  # ê's input first
        rows = [_row(f"input {wiring.inputs[j].text} in ±{halves[j]:g}", halves[j] * ns, **coefficients[j])
                for j in order]
        band = float(dom.get("origin_tol", 0.0)) * ns
        excluded = (f"|ė + {lambda_:g}·e{f' + {ki_lam:g}·∫e' if integral_gain else ''}| < {band:.3g} rad/s "
                    "(the anti-diagonal band of eq. (14))")
    act = actuator_limits
    if act["s_bar_limit_rad_per_s"] != float("inf"):
        rows.append(_row("SMC law deliverable: |τ_smc(s̄)| ≤ τ_cap(ω_max)", act["s_bar_limit_rad_per_s"],
                         e=lambda_, edot=1.0, integral_e=ki_lam))
    motor = actuator.motor
    lag = motor.inductance / motor.resistance
    return {
        "lambda_per_s": lambda_,
        "constraints": rows,
        "excluded": excluded,
        "assumed": {"steer_rate_max_rad_per_s": envelope.steer_rate_max,
                    "torque_capacity_nm": act["torque_capacity_nm"], "electrical_time_constant_s": lag,
                    "control_period_s": control_period},
        "assumptions": [
            f"torque delivered when commanded: the servo's lag L/R = {lag * 1e3:.3g} ms and the sampling at "
            f"Ts = {control_period * 1e3:.3g} ms are not in eq. (12)/(14) — the sampled-data certificate models both",
            f"rate governor inactive: |ω| ≤ {envelope.steer_rate_max:g} rad/s (the envelope's ω_max)",
            "K₁ bounds the terms of eq. (8) over the declared box and envelope (δ covers nothing measured)",
        ],
        "text": " and ".join(_text(r) for r in rows) + f" (e [rad], ė [rad/s], ∫e [rad·s]); {excluded} excluded; "
                f"|ω| ≤ {envelope.steer_rate_max:g} rad/s",
    }
