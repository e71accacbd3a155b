"""The Ackermann steering linkage: wheel angles, the steer inertia Mω(γ) and its Coriolis term (issue 25).

The configuration-dependent inertia M(γ) of eq. (1): the simulated plant (:mod:`stablefuzzy.plant.agv`) runs this
four-bar's shape through :mod:`stablefuzzy.plant.steer_shape` (the vehicle's linkage fields). ``derivations/
steer_linkage.py`` derives the same quantities with sympy (offline) and a test checks this module against its
output.

**Geometry** (x forward, y to the left, angles counter-clockwise = turning left). The kingpins stand at
K_L = (0, T/2) and K_R = (0, −T/2). Each knuckle carries a steering arm of length a behind the axle, at the
trapezoid's base angle β from the axle line, pointing inwards; a tie rod of length l = T − 2 a cos β joins the
two arm tips, so that both wheels are straight (δ_L = δ_R = 0) together. The four-bar (ground K_L K_R, left arm,
tie rod, right arm) gives the right wheel angle in closed form from the left one, δ_R = f(δ_L): the right arm
tip B is the intersection, on the uncrossed branch, of the circle of radius a about K_R with the circle of
radius l about the left arm tip A (the loop-closure equation |A(δ_L) − B(δ_R)| = l).

**Steer coordinate.** γ is the *mean* road-wheel angle, γ = (δ_L + δ_R)/2, so δ_L(γ) solves
δ_L + f(δ_L) = 2γ (Newton, to rounding). This choice is smooth (analytic) and mirror symmetric,
δ_L(−γ) = −δ_R(γ); the inner-wheel angle would make Mω only C⁰ at γ = 0 (the inner wheel changes sides), and
the left-wheel angle breaks the symmetry. The steer servo is assumed to turn in proportion to γ, so its
reflected inertia J_c (motor rotor n² Jm, column and the tie rod's small mass lumped in) does not depend on γ.

**Kinetic energy.** T_s = ½ J_c ω² + ½ J_w (δ̇_L² + δ̇_R²) = ½ Mω(γ) ω² with ω = γ̇ and

    Mω(γ) = J_c + J_w g(γ),      g = δ_L'² + δ_R'² = 2 + 2 ((1 − p)/(1 + p))²,      p = f'(δ_L(γ))
    dMω/dγ = J_w g'(γ),          g' = −16 f''(δ_L) (1 − p) / (1 + p)⁴

(δ_L' = 2/(1 + p), δ_R' = 2p/(1 + p)). The Euler–Lagrange equation of the steer axis is
τs = Mω(γ) ω̇ + ½ dMω/dγ ω², the only Christoffel symbol being Γ_γγγ = ½ dMω/dγ; it has the form of the
paper's Cs1 ω² term with a γ-dependent coefficient. Mω is linear in (J_c, J_w) with the known shape g(γ), which
keeps Ω of eq. (2) linear.

**Drive–steer coupling.** The structure of eq. (1) is kept: the coupling N of the kinetic energy N v ω is taken
to act on each knuckle with half its value in the knuckle's own angle, N v (δ̇_L + δ̇_R)/2; with the mean-angle
coordinate δ_L' + δ_R' = 2 identically, so N(γ) = N is constant, dN/dγ = 0 and the linkage adds no ω² term to
the drive row (the v ω terms of the Lagrangian cancel). A coupling through a knuckle-angle-dependent arm
(e.g. a kingpin offset, ∝ cos δ_i) would make N depend on γ; this model does not assume one.

**Sound bounds.** :meth:`SteerLinkage.inertia_rate_bound` and :meth:`SteerLinkage.inertia_range` enclose
dMω/dγ and Mω over |γ| ≤ γ_max with ball (interval) arithmetic (python-flint's ``arb``, imported only there):
the envelope is cut into sub-intervals, δ_L at each cut is enclosed by a verified sign change of
δ_L + f(δ_L) − 2γ, the enclosure of δ_L over each sub-interval follows from the monotonicity of δ_L + f(δ_L)
(proven on the enclosure, p > 0), and the formulas above — the same code as the NumPy path — are evaluated on
it. The result is a rigorous bound, not a sampled maximum.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError

__all__ = [
    "DEFAULT_LINKAGE",
    "LEFT",
    "MIN_TRANSMISSION_ANGLE",
    "RIGHT",
    "InertiaRange",
    "SteerLinkage",
]

#: Columns of :meth:`SteerLinkage.wheel_angles` and its derivatives.
LEFT, RIGHT = 0, 1
#: Smallest angle between tie rod and steering arm allowed over the steer envelope [rad] (20°): keeps the
#: four-bar away from its dead centre, where f' and f'' blow up. A non-degeneracy margin, not a design rule.
MIN_TRANSMISSION_ANGLE = math.radians(20.0)

_NEWTON_STEPS = 50
_NEWTON_TOL = 8.0 * np.finfo(float).eps  # [rad]; |δ_L| < π/2, so a few ulp of the angle
_CHECK_POINTS = 401  # validation grid over the envelope (the sound bounds do not rely on it)
_MAX_SPLITS = 40  # halvings of a cut whose enclosure is too coarse (2⁻⁴⁰ of a cut; then it is refused)
_ENCLOSURE_PAD = 1e-12  # [rad] half-width of the verified ball around each Newton solution (≫ its 1e-16 error)


class InertiaRange(NamedTuple):
    """A sound enclosure [low, high] of Mω(γ) over a steer envelope [kg·m²]."""

    low: float
    high: float


class _Geometry(NamedTuple):
    """The linkage constants in one number type (float for NumPy, ``arb`` for the sound bounds)."""

    arm: Any  # a [m]
    half_track: Any  # T/2 [m]
    tie_rod_sq: Any  # l² [m²]
    cos_beta: Any
    sin_beta: Any


class _FourBar(NamedTuple):
    """The four-bar at a left wheel angle: right arm direction u_R = (cos φ, sin φ), f', f'', transmissions."""

    cos_phi: Any
    sin_phi: Any
    slope: Any  # p = f'(δ_L) [1]
    curvature: Any  # q = f''(δ_L) [1/rad]
    transmission_left: Any  # sin of the angle between tie rod and left arm [1]
    transmission_right: Any  # sin of the angle between tie rod and right arm [1]


def _four_bar(cos_b: Any, sin_b: Any, geo: _Geometry, sqrt: Callable[[Any], Any]) -> _FourBar:
    """Loop closure of the four-bar from c = cos(β − δ_L), s = sin(β − δ_L): closed form and its derivatives.

    Written with arithmetic and ``sqrt`` only, so the same formulas serve float arrays and ``arb`` balls.
    Left arm u_L = (−s, −c), u_L' = (c, −s); right arm u_R = (cos φ, sin φ), u_R' = (−sin φ, cos φ) with
    φ = β + δ_R + π/2; tie rod E = A − B. Implicit differentiation of G = |E|² − l² = 0 gives
    f' = E·A' / E·B' and f'' = (a² − a E·u_L − 2 f' A'·B' + f'² (a² + a E·u_R)) / E·B'.
    """
    a, half = geo.arm, geo.half_track
    ax, ay = -a * sin_b, half - a * cos_b  # left arm tip A
    dx, dy = ax, ay + half  # D = A − K_R
    dd = dx * dx + dy * dy
    k = (dd + a * a - geo.tie_rod_sq) / (2.0 * a)  # |D| cos of the angle from D to u_R
    root = sqrt(dd - k * k)  # |D| sin of that angle (> 0: the uncrossed branch)
    cos_phi = (dx * k - dy * root) / dd
    sin_phi = (dy * k + dx * root) / dd
    ex, ey = ax - a * cos_phi, ay - (-half + a * sin_phi)  # E = A − B
    e_a = a * (ex * cos_b - ey * sin_b)  # E·A'
    e_b = a * (ey * cos_phi - ex * sin_phi)  # E·B'
    slope = e_a / e_b
    a_b = -a * a * (cos_b * sin_phi + sin_b * cos_phi)  # A'·B'
    e_ul = -a * (ex * sin_b + ey * cos_b)  # a E·u_L
    e_ur = a * (ex * cos_phi + ey * sin_phi)  # a E·u_R
    curvature = (a * a - e_ul - 2.0 * slope * a_b + slope * slope * (a * a + e_ur)) / e_b
    tie = sqrt(geo.tie_rod_sq)
    return _FourBar(cos_phi, sin_phi, slope, curvature, -e_a / (a * tie), -e_b / (a * tie))


def _shape(slope: Any) -> Any:
    """g = δ_L'² + δ_R'² = 2 + 2 ((1 − p)/(1 + p))² [1]."""
    w = (1.0 - slope) / (1.0 + slope)
    return 2.0 + 2.0 * w * w


def _shape_derivative(slope: Any, curvature: Any) -> Any:
    """dg/dγ = −16 f'' (1 − p) / (1 + p)⁴ [1/rad]."""
    w = 1.0 + slope
    w2 = w * w
    return -16.0 * curvature * (1.0 - slope) / (w2 * w2)


def _positive(owner: str, **values: float) -> None:
    for name, x in values.items():
        if not (math.isfinite(x) and x > 0.0):
            raise ParameterError(f"{owner}{name} = {x!r}: must be finite and > 0")


@dataclass(frozen=True, slots=True)
class SteerLinkage:
    """An Ackermann trapezoid steering linkage driven through the mean road-wheel angle γ (module notes).

    Attributes
    ----------
    wheelbase : float
        Wheelbase L [m] (the ideal Ackermann relation cot δ_o − cot δ_i = T/L).
    kingpin_track : float
        Distance T between the two kingpin axes [m].
    arm_length : float
        Steering arm length a, kingpin to tie-rod joint [m].
    arm_angle : float
        Base angle β of the trapezoid [rad]: angle between each steering arm and the axle line at straight
        ahead, the arms pointing rearwards and inwards; in (0, π/2).
    wheel_inertia : float
        Yaw inertia J_w of one wheel with its tyre, hub and knuckle about its kingpin axis [kg·m²].
    column_inertia : float
        Inertia J_c reflected to γ of everything that turns in proportion to γ: the steer motor's rotor n² Jm,
        gearing, column and linkage [kg·m²].
    steer_limit : float
        Steer envelope |γ| ≤ γ_max over which the four-bar is checked to be valid [rad], in (0, π/2).

    Notes
    -----
    The methods take γ as (batch,) [rad] (a scalar counts as a batch of one) and evaluate wherever the
    four-bar assembles, also beyond ``steer_limit`` (a plant may overshoot its stops); where it does not,
    they raise :class:`~stablefuzzy.errors.ParameterError` naming the angle.
    """

    wheelbase: float
    kingpin_track: float
    arm_length: float
    arm_angle: float
    wheel_inertia: float
    column_inertia: float
    steer_limit: float

    def __post_init__(self) -> None:
        owner = "SteerLinkage."
        _positive(owner, **{f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)})
        for name in ("arm_angle", "steer_limit"):
            if not getattr(self, name) < 0.5 * math.pi:
                raise ParameterError(f"{owner}{name} = {getattr(self, name)!r}: must be < π/2")
        if not self.tie_rod_length > 0.0:
            raise ParameterError(
                f"{owner}kingpin_track = {self.kingpin_track!r}, arm_length = {self.arm_length!r}, arm_angle = "
                f"{self.arm_angle!r}: the tie rod T − 2 a cos β = {self.tie_rod_length!r} m must be > 0"
            )
        self._check_envelope()

    def _check_envelope(self) -> None:
        """The four-bar assembles over |γ| ≤ steer_limit, with transmission angles ≥ MIN_TRANSMISSION_ANGLE."""
        gamma = np.linspace(-self.steer_limit, self.steer_limit, _CHECK_POINTS)
        left = self._left_angle(gamma, strict=False)
        with np.errstate(invalid="ignore"):
            bar = self._bar(left)
            worst = np.minimum(bar.transmission_left, bar.transmission_right)
        bad = ~(worst >= math.sin(MIN_TRANSMISSION_ANGLE))
        if bad.any():
            i = int(np.argmax(bad))
            raise ParameterError(
                f"SteerLinkage {self}: not a valid four-bar at γ = {gamma[i]:.6g} rad inside the steer limit "
                f"(it does not assemble, or the tie rod is within {math.degrees(MIN_TRANSMISSION_ANGLE):g}° of "
                f"dead centre: sin μ = {float(worst[i]):.4g})"
            )

    # ---- derived quantities ---------------------------------------------------------------------------
    @property
    def tie_rod_length(self) -> float:
        """Tie rod length l = T − 2 a cos β [m] (both wheels straight together)."""
        return self.kingpin_track - 2.0 * self.arm_length * math.cos(self.arm_angle)

    def _geometry(self) -> _Geometry:
        return _Geometry(
            self.arm_length,
            0.5 * self.kingpin_track,
            self.tie_rod_length**2,
            math.cos(self.arm_angle),
            math.sin(self.arm_angle),
        )

    def _bar(self, left: NDArray[np.float64]) -> _FourBar:
        u = self.arm_angle - left
        return _four_bar(np.cos(u), np.sin(u), self._geometry(), np.sqrt)

    def _right_from_bar(self, bar: _FourBar) -> NDArray[np.float64]:
        """δ_R from u_R: the angle from u_R(0) = (−sin β, cos β) to u_R."""
        cb, sb = math.cos(self.arm_angle), math.sin(self.arm_angle)
        out: NDArray[np.float64] = np.arctan2(
            -sb * bar.sin_phi - cb * bar.cos_phi, cb * bar.sin_phi - sb * bar.cos_phi
        )
        return out

    def _left_angle(self, gamma: NDArray[np.float64], *, strict: bool = True) -> NDArray[np.float64]:
        """δ_L(γ): Newton on δ_L + f(δ_L) = 2γ from δ_L = γ (quadratic; 4 steps at |γ| = 0.5 rad)."""
        left = gamma.copy()
        with np.errstate(invalid="ignore"):
            for _ in range(_NEWTON_STEPS):
                bar = self._bar(left)
                step = (left + self._right_from_bar(bar) - 2.0 * gamma) / (1.0 + bar.slope)
                left = left - step
                if not np.any(np.abs(step) > _NEWTON_TOL):  # NaN (no assembly) counts as done, caught below
                    break
            else:  # not converged (only seen at the edge of assembly): no solution
                left[np.abs(step) > _NEWTON_TOL] = np.nan
        if strict and not np.all(np.isfinite(left)):
            i = int(np.argmax(~np.isfinite(left)))
            raise ParameterError(f"the steering linkage does not assemble at γ = {float(gamma[i])!r} rad")
        return left

    def _solve(self, gamma: ArrayLike) -> tuple[NDArray[np.float64], _FourBar]:
        g = np.atleast_1d(np.asarray(gamma, dtype=float))
        if g.ndim != 1:
            raise ParameterError(f"gamma must have shape (batch,), got {np.shape(gamma)}")
        if not np.all(np.isfinite(g)):
            raise ParameterError(f"gamma must be finite, got {g[~np.isfinite(g)][0]!r}")
        left = self._left_angle(g)
        return left, self._bar(left)

    # ---- batch-first evaluation -------------------------------------------------------------------------
    def four_bar_output(self, delta_left: ArrayLike) -> NDArray[np.float64]:
        """δ_R = f(δ_L), the four-bar's closed form (loop closure), (batch,) [rad] for left angles (batch,) [rad]."""
        d = np.atleast_1d(np.asarray(delta_left, dtype=float))
        with np.errstate(invalid="ignore"):
            out = self._right_from_bar(self._bar(d))
        if not np.all(np.isfinite(out)):
            i = int(np.argmax(~np.isfinite(out)))
            raise ParameterError(f"the steering linkage does not assemble at δ_L = {float(d.ravel()[i])!r} rad")
        return out

    def wheel_angles(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Road-wheel angles (δ_L, δ_R), (batch, 2) [rad], columns :data:`LEFT`, :data:`RIGHT`, at γ (batch,) [rad]."""
        left, bar = self._solve(gamma)
        return np.stack([left, self._right_from_bar(bar)], axis=1)

    def wheel_angle_derivatives(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """(dδ_L/dγ, dδ_R/dγ) = (2, 2p)/(1 + p), (batch, 2) [1]; the two add up to 2."""
        p = self._solve(gamma)[1].slope
        return np.stack([2.0 / (1.0 + p), 2.0 * p / (1.0 + p)], axis=1)

    def wheel_angle_second_derivatives(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """(d²δ_L/dγ², d²δ_R/dγ²) = (−1, 1)·4 f''/(1 + p)³, (batch, 2) [1/rad]."""
        bar = self._solve(gamma)[1]
        second = -4.0 * bar.curvature / (1.0 + bar.slope) ** 3
        return np.stack([second, -second], axis=1)

    def inertia_factor(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """g(γ) = δ_L'² + δ_R'², (batch,) [1]: Mω = J_c + J_w g (g(0) = 2, even in γ)."""
        return np.asarray(_shape(self._solve(gamma)[1].slope), dtype=float)

    def inertia_factor_derivative(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """dg/dγ, (batch,) [1/rad] (odd in γ)."""
        bar = self._solve(gamma)[1]
        return np.asarray(_shape_derivative(bar.slope, bar.curvature), dtype=float)

    def steer_inertia(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Mω(γ) = J_c + J_w (δ_L'² + δ_R'²), (batch,) [kg·m²]: the steer inertia reflected to γ."""
        return self.column_inertia + self.wheel_inertia * self.inertia_factor(gamma)

    def steer_inertia_derivative(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """dMω/dγ = J_w dg/dγ, (batch,) [kg·m²/rad]."""
        return self.wheel_inertia * self.inertia_factor_derivative(gamma)

    def coriolis_torque(self, gamma: ArrayLike, omega: ArrayLike) -> NDArray[np.float64]:
        """½ dMω/dγ ω² [N·m], (batch,): the Christoffel term of the steer row (Γ_γγγ ω², Γ_γγγ = ½ dMω/dγ).

        ``omega`` [rad/s] broadcasts against ``gamma`` (batch,). The drive row gets none (dN/dγ = 0).
        """
        dm = self.steer_inertia_derivative(gamma)
        w = np.broadcast_to(np.asarray(omega, dtype=float), dm.shape)
        return np.asarray(0.5 * dm * w * w, dtype=float)

    def ackermann_error(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Outer-wheel angle minus its ideal value, δ_o − δ_o*, (batch,) [rad] (positive: too little Ackermann).

        The ideal δ_o* obeys cot δ_o* − cot δ_i = T/L for the inner angle δ_i (the left wheel for γ > 0),
        written tan δ_o* = tan δ_i / (1 + (T/L) |tan δ_i|) so that it is finite at γ = 0 (error 0) and odd in γ.
        """
        angles = self.wheel_angles(gamma)
        g = np.atleast_1d(np.asarray(gamma, dtype=float))
        turning_left = g >= 0.0
        inner = np.where(turning_left, angles[:, LEFT], angles[:, RIGHT])
        outer = np.where(turning_left, angles[:, RIGHT], angles[:, LEFT])
        t = np.tan(inner)
        ideal = np.arctan(t / (1.0 + self.kingpin_track / self.wheelbase * np.abs(t)))
        return np.asarray(outer - ideal, dtype=float)

    # ---- sound enclosures over an envelope ------------------------------------------------------------
    def inertia_rate_bound(self, gamma_max: float, omega_max: float, *, subintervals: int = 2048) -> float:
        """A rigorous upper bound on |Ṁω| = |dMω/dγ|·|ω| over |γ| ≤ γ_max, |ω| ≤ ω_max [kg·m²/s].

        Ball arithmetic (python-flint ``arb``) over ``subintervals`` equal cuts of [−γ_max, γ_max] (module notes);
        the bound tends to the true maximum as the cuts get finer (within 1 % at the default for the default
        linkage). This is the bound on |Ṁ| that K₂ of eq. (8) needs (the only γ-dependent entry of M is Mω).
        Raises ParameterError if the enclosure cannot be proven (the linkage degenerates on the envelope).
        """
        _positive("inertia_rate_bound: ", gamma_max=float(gamma_max))
        if not (math.isfinite(omega_max) and omega_max >= 0.0):
            raise ParameterError(f"inertia_rate_bound: omega_max = {omega_max!r}: must be finite and >= 0")
        balls = _Balls(self)
        arb = balls.arb
        worst = arb(0)
        for p, q in balls.enclosures(float(gamma_max), subintervals):
            worst = worst.max(abs(_shape_derivative(p, q)))
        bound = worst * arb(self.wheel_inertia) * arb(float(omega_max))
        return math.nextafter(float(bound.upper()), math.inf)

    def inertia_range(self, gamma_max: float, *, subintervals: int = 2048) -> InertiaRange:
        """A rigorous enclosure [low, high] of Mω(γ) over |γ| ≤ γ_max [kg·m²] (as :meth:`inertia_rate_bound`)."""
        _positive("inertia_range: ", gamma_max=float(gamma_max))
        balls = _Balls(self)
        arb = balls.arb
        jc, jw = arb(self.column_inertia), arb(self.wheel_inertia)
        floor = float((jc + 2 * jw).lower())  # g ≥ 2 for every γ: clips the ball's overshoot below it
        lo, hi = math.inf, -math.inf
        for p, _ in balls.enclosures(float(gamma_max), subintervals):
            m = jc + jw * _shape(p)
            lo, hi = min(lo, max(float(m.lower()), floor)), max(hi, float(m.upper()))
        return InertiaRange(math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf))


class _Balls:
    """The linkage in ball arithmetic (python-flint ``arb``): the sound side of the module (module notes)."""

    def __init__(self, linkage: SteerLinkage) -> None:
        try:
            from flint import arb
        except ModuleNotFoundError as exc:  # optional (the test extra): K₂ uses steer_shape's exact bounds
            raise ModuleNotFoundError(
                "SteerLinkage.inertia_rate_bound and .inertia_range need python-flint (pip install python-flint)"
            ) from exc
        self.arb = arb
        self.linkage = linkage
        self.beta = arb(linkage.arm_angle)
        a, half = arb(linkage.arm_length), arb(linkage.kingpin_track) / 2
        self.geo = _Geometry(a, half, (2 * half - 2 * a * self.beta.cos()) ** 2, self.beta.cos(), self.beta.sin())

    def bar(self, ball: Any) -> _FourBar:
        u = self.beta - ball
        return _four_bar(u.cos(), u.sin(), self.geo, lambda x: x.sqrt())

    def _excess(self, x: float, gamma: float) -> Any:
        """δ_L + f(δ_L) − 2γ at the exact point δ_L = x (a ball)."""
        b, geo = self.bar(self.arb(x)), self.geo
        right = self.arb.atan2(-geo.sin_beta * b.sin_phi - geo.cos_beta * b.cos_phi,
                               geo.cos_beta * b.sin_phi - geo.sin_beta * b.cos_phi)
        return self.arb(x) + right - 2 * self.arb(gamma)

    def left_enclosures(self, gammas: NDArray[np.float64]) -> list[tuple[float, float]]:
        """[lo, hi] ∋ δ_L(γ) for each γ: Newton's value ± a pad, with δ_L + f(δ_L) − 2γ proven < 0 at lo, > 0 at hi.

        Together with f' > 0 on a piece (:meth:`piece`) the sign change pins the root of the branch.
        """
        out = []
        for gamma, left in zip(gammas, self.linkage._left_angle(gammas, strict=False), strict=True):
            lo, hi = float(left) - _ENCLOSURE_PAD, float(left) + _ENCLOSURE_PAD
            if not (math.isfinite(left) and self._excess(lo, gamma) < 0 and self._excess(hi, gamma) > 0):
                raise ParameterError(f"the steering linkage does not assemble at γ = {float(gamma)!r} rad "
                                     "(or δ_L(γ) could not be enclosed there)")
            out.append((lo, hi))
        return out

    def piece(self, start: tuple[float, float], stop: tuple[float, float]) -> tuple[Any, Any] | None:
        """Balls (p, q) ⊇ (f', f'') over the hull of two δ_L enclosures; None unless p > 0 is proven there and
        g, g' come out finite (a wide ball can overshoot below 0 in (1 + p)⁴: the piece is then halved)."""
        b = self.bar(self.arb(min(start[0], stop[0])).union(self.arb(max(start[1], stop[1]))))
        if not (b.slope.is_finite() and b.curvature.is_finite() and b.slope > 0):
            return None
        if not (_shape(b.slope).is_finite() and _shape_derivative(b.slope, b.curvature).is_finite()):
            return None
        return b.slope, b.curvature

    def enclosures(self, gamma_max: float, subintervals: int) -> list[tuple[Any, Any]]:
        """Balls (p, q) ⊇ (f', f'') of δ_L(Γ) for pieces Γ covering [−γ_max, γ_max].

        The pieces are the ``subintervals`` equal cuts, each halved again (up to 40 times) where the enclosure
        is too coarse to prove f' > 0 or to keep g, g' finite.
        """
        if isinstance(subintervals, bool) or not isinstance(subintervals, int) or subintervals < 1:
            raise ParameterError(f"subintervals = {subintervals!r}: must be an integer >= 1")
        cuts = np.linspace(-gamma_max, gamma_max, subintervals + 1)  # exact ends: linspace sets both
        ends = self.left_enclosures(cuts)
        stack = [(cuts[k], cuts[k + 1], ends[k], ends[k + 1], 0) for k in reversed(range(subintervals))]
        out = []
        while stack:
            g0, g1, e0, e1, depth = stack.pop()
            balls = self.piece(e0, e1)
            if balls is not None:
                out.append(balls)
                continue
            mid = 0.5 * (g0 + g1)
            if depth >= _MAX_SPLITS or not g0 < mid < g1:
                raise ParameterError(f"the steering linkage degenerates on γ ∈ [{g0!r}, {g1!r}] rad (f' not > 0)")
            em = self.left_enclosures(np.array([mid]))[0]
            stack += [(mid, g1, em, e1, depth + 1), (g0, mid, e0, em, depth + 1)]
        return out


#: The golf-car linkage (estimates, docs/plant.md "Steering linkage (issue 25)"): L and Mω(0) = J_c + 2 J_w
#: equal ``vehicle.wheelbase`` and ``vehicle.steer_inertia`` of the default parameter file (a test checks).
DEFAULT_LINKAGE = SteerLinkage(
    wheelbase=1.65,
    kingpin_track=0.76,
    arm_length=0.11,
    arm_angle=math.radians(72.0),
    wheel_inertia=0.25,
    column_inertia=4.5,
    steer_limit=0.5,
)
