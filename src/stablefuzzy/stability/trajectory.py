"""Along simulated trajectories: how often V̇ > 0 outside the boundary layer (eq. (6)-(8)), and how much of the time
the state lies in the sampled-data certificate's region (Theorem S)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import STEER

if TYPE_CHECKING:
    from stablefuzzy.simulate import SimulationResult
    from stablefuzzy.stability.certificate import Certificate
    from stablefuzzy.stability.sampled import SampledCertificate

__all__ = ["lyapunov_rate_positive_fraction", "region_fraction", "samples_outside_layer"]


def lyapunov_rate_positive_fraction(
    t: NDArray[np.float64],
    s: NDArray[np.float64],
    V: NDArray[np.float64],
    *,
    boundary_layer: float | NDArray[np.float64],
) -> NDArray[np.float64]:
    """Fraction of the samples outside the boundary layer where V̇ > 0, per batch member (eq. (6)-(8)).

    Eq. (12) / (14) make V = ½ sᵀ M s non-increasing outside the boundary layer; along simulated trajectories
    this measures how often that fails. V̇ at sample k is the *forward* difference
    (V[k+1] − V[k]) / (t[k+1] − t[k]), so the last sample (which has none) is not counted. Sample k counts
    when s[k] lies outside the layer, |s[k]| > Φ (for a vector s: in at least one component, i.e. s outside
    the box |sᵢ| ≤ Φᵢ); samples inside the layer, and samples where s, V[k] or V[k+1] is not finite (the tail
    of a diverged member), are excluded. V̇ > 0 is strict: a constant V does not count.

    Parameters
    ----------
    t : ndarray, shape (n_time,)
        Sample times, strictly increasing, n_time ≥ 2 [s].
    s : ndarray, shape (batch, n_time) or (batch, n_time, n_s)
        Sliding variable of eq. (5) [rad/s, or the unit of each component].
    V : ndarray, shape (batch, n_time)
        V = ½ sᵀ M s along the same samples (eq. (6)) [J, or the mixed unit of M].
    boundary_layer : float or ndarray of shape (n_s,)
        Φ > 0 (per component for a vector s) [unit of s].

    Returns
    -------
    ndarray, shape (batch,)
        The fraction in [0, 1]; NaN for a member with no counted sample outside the layer (nothing was
        measured: :func:`samples_outside_layer` gives the count).

    Raises
    ------
    ValueError
        Shapes that do not match, t not strictly increasing, or Φ not finite and positive.
    """
    n_out, n_pos = _counts(t, s, V, boundary_layer)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n_out > 0, n_pos / np.maximum(n_out, 1), np.nan)


def samples_outside_layer(
    t: NDArray[np.float64], s: NDArray[np.float64], V: NDArray[np.float64], *,
    boundary_layer: float | NDArray[np.float64],
) -> NDArray[np.int64]:
    """Number of samples counted by :func:`lyapunov_rate_positive_fraction` (outside the layer, finite), per member."""
    return _counts(t, s, V, boundary_layer)[0]


def _counts(t, s, V, boundary_layer) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    t = np.asarray(t, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    v = np.asarray(V, dtype=np.float64)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ParameterError(f"lyapunov_rate_positive_fraction: t must be finite, strictly increasing, ≥ 2 samples, "
                             f"got shape {t.shape}")
    if v.ndim != 2 or v.shape[1] != t.size:
        raise ParameterError(f"lyapunov_rate_positive_fraction: V must be (batch, {t.size}), got {v.shape}")
    if s.shape[:2] != v.shape or s.ndim not in (2, 3):
        raise ParameterError(f"lyapunov_rate_positive_fraction: s must be {v.shape} or {v.shape} + (n_s,), "
                             f"got {s.shape}")
    phi = np.asarray(boundary_layer, dtype=np.float64)
    n_s = 1 if s.ndim == 2 else s.shape[2]
    if phi.ndim > 1 or (phi.ndim == 1 and phi.size != n_s) or not np.all(np.isfinite(phi)) or not np.all(phi > 0):
        raise ParameterError(f"lyapunov_rate_positive_fraction: boundary_layer must be > 0, scalar or ({n_s},), "
                             f"got {boundary_layer!r}")
    s3 = s.reshape(*v.shape, n_s)[:, :-1]
    outside = (np.abs(s3) > phi).any(axis=2)
    dv = np.diff(v, axis=1) / np.diff(t)
    counted = outside & np.isfinite(s3).all(axis=2) & np.isfinite(dv)
    n_out = counted.sum(axis=1)
    n_pos = (counted & (dv > 0)).sum(axis=1)
    return n_out, n_pos


def region_fraction(result: SimulationResult, certificate: SampledCertificate | Certificate) -> NDArray[np.float64]:
    """Fraction of the recorded samples whose steer state lies in the certified region, per batch member.

    *Sampled-data certificate* (Theorem S, docs/stability.md) that holds: the region is the ellipsoid
    V = xᵀPx ≤ c_max with x = (e, ė, i) [+ the P(I+D)'s integral z] [+ the held pair with a delay]. The
    simulation records e = γ_d − γ, the sliding variable s = −(ė + λe) of eq. (5) and the current i, so a
    sample counts as inside when (e, ė, i), ė = −s − λe, lies in the ellipsoid's projection onto (e, ė, i):
    xᵀ Q x ≤ c_max with Q = ((P⁻¹)₁₁)⁻¹, the (e, ė, i) block of P⁻¹ inverted. Exact for x = (e, ė, i); with
    z or a held pair it is the necessary condition (those components are not recorded). Proven by condition S2
    (ℓ1 small gain), the region is the initial box |xⱼ| ≤ hⱼ from which the guarantee holds; (e, ė, i) are
    checked, z and a held pair are not recorded (the necessary condition again).

    *Eq. (12) / (14) certificate* with its physical region (:func:`stablefuzzy.regions.certified_region`): a
    sample counts when every constraint |c_e e + c_ė ė| ≤ bound holds. Constraints on the P(I+D)'s second
    input involve the controller's integral, which is not recorded: they are skipped, so for the P(I+D) the
    fraction is an upper bound (the necessary condition).

    Non-finite samples (a diverged member's tail) are not counted.

    Parameters
    ----------
    result : SimulationResult
        Recorded with ``error``, ``sliding`` and ``current`` (``record="full"`` or the default).
    certificate : SampledCertificate or Certificate
        A certificate that holds (``region`` carries P and c_max, or the constraints).

    Returns
    -------
    ndarray, shape (batch,)
        The fraction in [0, 1]; NaN for a member with no finite sample.

    Raises
    ------
    ValueError
        The certificate does not hold or has no region, or the result lacks the recorded signals.
    """
    if not certificate.holds:
        raise ParameterError(f"region_fraction: the certificate is {certificate.verdict.value}: it has no region")
    if certificate.region is None:
        raise ParameterError("region_fraction: the certificate carries no region (design it with the suite)")
    if result.error is None or result.sliding is None or result.current is None:
        raise ParameterError("region_fraction: the result must record error, sliding and current")
    region = certificate.typed_region()
    assert region is not None  # it holds and carries a region
    lam = float(certificate.region["lambda_per_s"])
    e = result.error[:, :, STEER]
    edot = -result.sliding[:, :, STEER] - lam * e
    cur = result.current[:, :, STEER]
    finite, inside_all = region.finite(e, edot, cur), region.contains(e, edot, cur)
    n = finite.sum(axis=1)
    inside = inside_all.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, inside / np.maximum(n, 1), np.nan)
