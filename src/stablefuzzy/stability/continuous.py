"""Sound stability certificates for the fuzzy SMC (eq. (12)) and the fuzzy PD / P(I+D) (eq. (14)).

The paper's condition: the fuzzy controller's crisp output has the sign of the SMC law and at least its
magnitude, |τ_smc(s̄)| ≤ |τ_fuzzy(s̄)| for every s̄ (eq. (12)), and for the fuzzy PD at every point of the
state space, with τ_smc evaluated at ŝ = ê + ê̇ (eq. (14)). Then V = ½ sᵀ M s keeps V̇ ≤ 0 outside the
boundary layer (eq. (6)-(8)). We check it **soundly**, by branch and bound over boxes of the input domain:

1. *Enclosure.* On a box of inputs, every term's membership lies between its values at the box's ends (at 1
   where the box meets the plateau): triangles and trapezoids are unimodal. Firing strengths (min/prod, NOT,
   max/probor, weights) are monotone in the memberships, so they lie between rule strengths computed from the
   lower and the upper memberships. The aggregated set is pointwise non-decreasing in every firing strength,
   so its area A and its moments M₊ = ∫_{y>0} yμ, M₋ = ∫_{y<0} yμ are monotone too; the exact closed forms
   at the lower and the upper strengths (:meth:`FuzzySystem.split_moments`) bound them, and the centroid
   (M₋ + M₊)/A is enclosed by interval division. The SMC law is odd and non-decreasing in s̄, so it is
   bounded by its values at the ends of the box's range of s̄ (or ŝ).
2. *Decision.* The margin is relative, r = sign(s̄)·τ_fuzzy / |τ_smc| − 1, and the condition is r ≥ 0
   (which also demands the same sign). A box whose enclosure gives r ≥ 0 is certified; a box whose midpoint,
   evaluated exactly, gives r < −ε_round is a *witness* of violation; for the fuzzy PD a box the enclosure
   leaves open is tried by the slope test (:class:`_SlopeTest`: a lower bound of σ(τ_fuzzy − (1 + m)τ_smc) from
   one exact evaluation and the slope enclosure of the centroid, :mod:`.monotone` — of second order, so the
   boxes next to the band need not be narrower than a fraction of it); any other box is bisected (1-D) or split
   along its longer side (2-D). A box smaller than ``box_tol`` that is neither is reported *undecided*.
3. *The origin.* At s̄ = 0 both sides vanish; the relative condition is undefined there. The certificate
   covers ``origin_tol ≤ |s̄|`` (``|ŝ| ≥ origin_tol`` for the fuzzy PD: a thin band along the anti-diagonal is
   excluded), with ``origin_tol`` a stated fraction of the boundary layer Φ. Inside the boundary layer the
   SMC law is the smoothed sat(s̄/Φ)(K₁ + K₂|s̄|), which is what the fuzzy controller must dominate.

Rounding: every enclosure is widened by ``1e-12`` of the output range and a violation must exceed ``1e-12``
in relative margin, far above the ≈1e-15 rounding of the closed-form integrals.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._jit import notice_first_compilation
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy._chunks import c_writeable
from stablefuzzy.fuzzy._pl_bounds import mamdani_enclose
from stablefuzzy.fuzzy.system import FuzzySystem
from stablefuzzy.stability.certificate import Certificate, Condition, Verdict
from stablefuzzy.stability.monotone import corner_lower, edge_lower, slopes, supports_slopes

__all__ = ["certify_fpd", "certify_fsmc", "enclose", "margin_1d", "margin_2d"]

_ROUND = 1e-12


# ---------------------------------------------------------------------------------------------- enclosure
def enclose(
    system: FuzzySystem, lo: NDArray[np.float64], hi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sound bounds of the crisp output of an exact Mamdani system over boxes of inputs.

    Parameters
    ----------
    system : FuzzySystem
        Mamdani, piecewise-linear input and output terms (``is_exact`` and ``compiled.inputs_pl``).
    lo, hi : ndarray, shape (batch, n_in)
        The boxes, in the units of the inputs (clipped to the input ranges as the system does).

    Returns
    -------
    (ndarray, ndarray), each (batch, n_out)
        Lower and upper bounds of the centroid over each box (the output range where nothing may fire).
    """
    if not (system.is_exact and system.compiled.inputs_pl):
        raise ParameterError(f"system {system.name!r}: certificates need piecewise-linear input and output terms")
    notice_first_compilation()
    c = system.compiled
    box = mamdani_enclose(c_writeable(np.asarray(lo)), c_writeable(np.asarray(hi)), c.packed_f, c.packed_i)
    width = c.out_rng[:, 1] - c.out_rng[:, 0]
    return box[..., 0] - _ROUND * width, box[..., 1] + _ROUND * width


# ---------------------------------------------------------------------------------------------- margins
def margin_1d(
    fuzzy: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    law: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    s: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Relative margin r = sign(s)·τ_fuzzy(s)/|τ_smc(s)| − 1 at points s ≠ 0 (eq. (12) holds where r ≥ 0)."""
    return np.sign(s) * fuzzy(s) / np.abs(law(s)) - 1.0


def margin_2d(
    fuzzy: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    law: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    x: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Relative margin at normalised states x = (ê̇, ê) (batch, 2), against τ_smc(ŝ = ê̇ + ê) (eq. (14))."""
    s = x.sum(axis=1)
    return np.sign(s) * fuzzy(x) / np.abs(law(s)) - 1.0


def _box_margin_lower(
    f_lo: NDArray[np.float64],
    f_hi: NDArray[np.float64],
    law_a: NDArray[np.float64],
    law_b: NDArray[np.float64],
    positive: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """Lower bound of r over boxes on one side of s = 0, law increasing: |law| ∈ [|law_a|, |law_b|]."""
    # Positive side: r = f / law, f ∈ [f_lo, f_hi], law ∈ [law_a, law_b] > 0.
    # Negative side: r = −f / |law|, −f ∈ [−f_hi, −f_lo].
    g_lo = np.where(positive, f_lo, -f_hi)
    la, lb = np.abs(law_a), np.abs(law_b)
    small, large = np.minimum(la, lb), np.maximum(la, lb)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(g_lo >= 0, g_lo / large, g_lo / small) - 1.0


def _finish(search, condition, verdict, domain, method, *, witness=None, undecided=None):
    """The certificate from the search's state ``(best_r, best_x, lower, n_boxes)`` and its verdict."""
    best_r, best_x, lower, n_boxes = search
    return Certificate(
        condition=condition,
        verdict=verdict,
        min_margin=float(best_r),
        worst_point=tuple(float(v) for v in np.atleast_1d(best_x)),
        certified_lower_bound=float(lower),
        witness=None if witness is None else tuple(float(v) for v in np.atleast_1d(witness)),
        undecided_box=undecided,
        domain=domain,
        method=method,
        n_boxes=int(n_boxes),
    )


def certify_fsmc(
    smc: SwitchingLaw,
    fsmc: FuzzySMCLaw,
    *,
    domain: float,
    origin_tol: float | None = None,
    box_tol: float | None = None,
    max_boxes: int = 2_000_000,
    margin: float = 0.0,
) -> Certificate:
    """Certify eq. (12) for a fuzzy SMC over s̄ ∈ [−domain, −origin_tol] ∪ [origin_tol, domain].

    Parameters
    ----------
    smc : object
        The SMC law it fuzzifies: ``smc.torque(s_bar)`` = sat(s̄/Φ)(K₁ + K₂|s̄|) [N·m], odd and
        non-decreasing, and ``smc.boundary_layer`` Φ [rad/s].
    fsmc : object
        The fuzzy SMC: ``fsmc.system`` (one-input exact Mamdani system on the normalised s̄/``fsmc.input_scale``)
        and ``fsmc.output_scale`` [N·m per unit output]; its crisp torque is ``output_scale · u(s̄ / input_scale)``.
    domain : float
        Largest |s̄| checked [rad/s].
    origin_tol : float, optional
        Excluded neighbourhood of s̄ = 0 [rad/s]; default 1e-6·Φ.
    box_tol : float, optional
        Smallest box width before a box is reported undecided [rad/s]; default 1e-9·domain.
    max_boxes : int
        Budget of boxes; when exhausted the remaining boxes make the verdict undecided.
    margin : float
        The relative margin to prove, r ≥ ``margin`` ≥ 0 [-] (0: eq. (12) itself). A box is certified when its
        lower bound of r is ≥ ``margin``, a midpoint with r < margin − 1e-12 is a witness; so ``holds`` means
        ``certified_lower_bound ≥ margin``.
    """
    fsmc = getattr(fsmc, "law", fsmc)  # a SteerController: its law
    phi = float(smc.boundary_layer)
    origin_tol = 1e-6 * phi if origin_tol is None else float(origin_tol)
    box_tol = 1e-9 * domain if box_tol is None else float(box_tol)
    if not (0 < origin_tol < domain):
        raise ParameterError(f"certify_fsmc: need 0 < origin_tol < domain, got {origin_tol}, {domain}")
    if not margin >= 0:
        raise ParameterError(f"certify_fsmc: margin must be ≥ 0, got {margin}")
    system: FuzzySystem = fsmc.system
    n_scale = float(fsmc.input_scale)
    g = float(fsmc.output_scale)

    def fuzzy(s: NDArray[np.float64]) -> NDArray[np.float64]:
        return g * system.evaluate((s / n_scale)[:, None])[:, 0]

    # Initial boxes: the input vertices (scaled) and a geometric grid towards the origin, on both sides.
    verts = np.unique(np.abs(system.compiled.in_p[0, : system.inputs[0].n_terms].ravel()) * n_scale)
    verts = verts[(verts > origin_tol) & (verts < domain)]
    first = verts.min() if verts.size else domain
    geo = np.geomspace(origin_tol, first, max(2, int(np.ceil(np.log2(first / origin_tol))) + 1))
    edges = np.unique(np.concatenate((geo, verts, [domain])))
    pos = np.stack((edges[:-1], edges[1:]), axis=1)
    boxes = np.vstack((pos, -pos[:, ::-1]))
    return _branch_and_bound_1d(
        boxes,
        fuzzy,
        smc.torque,
        system,
        n_scale=n_scale,
        g=g,
        box_tol=box_tol,
        max_boxes=max_boxes,
        margin=float(margin),
        domain={
            "s_bar_min": origin_tol,
            "s_bar_max": domain,
            "unit": "rad/s",
            "margin": float(margin),
            "origin": f"|s̄| < {origin_tol:.3g} excluded (both sides vanish at 0)",
        },
    )


def _branch_and_bound_1d(boxes, fuzzy, law, system, *, n_scale, g, box_tol, max_boxes, margin, domain):
    best_r, best_x = np.inf, 0.0
    lower = np.inf
    n_boxes = 0
    while boxes.size:
        n_boxes += boxes.shape[0]
        a, b = boxes[:, 0], boxes[:, 1]
        mid = 0.5 * (a + b)
        r_mid = margin_1d(fuzzy, law, mid)
        k = int(np.argmin(r_mid))
        if r_mid[k] < best_r:
            best_r, best_x = r_mid[k], mid[k]
        if r_mid[k] < margin - _ROUND:
            return _finish((best_r, best_x, lower, n_boxes), Condition.EQ12, Verdict.VIOLATED, domain,
                           "branch and bound: exact point evaluation found a violation", witness=mid[k])
        f_lo, f_hi = enclose(system, (a / n_scale)[:, None], (b / n_scale)[:, None])
        positive = a > 0
        r_lo = _box_margin_lower(g * f_lo[:, 0], g * f_hi[:, 0], law(a), law(b), positive)
        done = r_lo >= margin
        if done.any():
            lower = min(lower, float(r_lo[done].min()))
        rest = boxes[~done]
        if rest.size == 0:
            break
        width = rest[:, 1] - rest[:, 0]
        if (width < box_tol).any() or n_boxes > max_boxes:
            j = int(np.argmin(width))
            und = ((float(rest[j, 0]), float(rest[j, 1])),)
            return _finish((best_r, best_x, lower, n_boxes), Condition.EQ12, Verdict.UNDECIDED, domain,
                           "branch and bound stopped by box_tol / max_boxes", undecided=und)
        m = 0.5 * (rest[:, 0] + rest[:, 1])
        boxes = np.vstack((np.stack((rest[:, 0], m), 1), np.stack((m, rest[:, 1]), 1)))
    return _finish((best_r, best_x, lower, n_boxes), Condition.EQ12, Verdict.HOLDS, domain,
                   "branch and bound with interval enclosures of the exact centroid (sound)")


def certify_fpd(
    smc: SwitchingLaw,
    fpd: FuzzyPDLaw,
    *,
    domain: tuple[tuple[float, float], tuple[float, float]] = ((-1.0, 1.0), (-1.0, 1.0)),
    origin_tol: float | None = None,
    box_tol: float | None = None,
    max_boxes: int = 8_000_000,
    margin: float = 0.0,
    slope_test: bool = True,
) -> Certificate:
    """Certify eq. (14) for a two-input fuzzy PD (or P(I+D)) over a box of its normalised inputs.

    Parameters
    ----------
    smc : object
        ``smc.torque(s_bar)`` [N·m] and ``smc.boundary_layer`` Φ [rad/s].
    fpd : object
        ``fpd.system`` (two-input exact Mamdani system on normalised inputs x₁, x₂), ``fpd.input_scale``
        N_s [rad/s] with s̄ = N_s·(x₁ + x₂) (eq. (13)), and ``fpd.output_scale`` [N·m per unit output].
    domain : ((lo, hi), (lo, hi))
        The box of normalised inputs checked [-].
    origin_tol : float, optional
        Excluded band |x₁ + x₂| < origin_tol around the anti-diagonal [-]; default 1 % of the boundary layer,
        0.01·Φ/N_s. (Boxes must be narrower than the band to decide the relative condition next to it, and the
        band runs the whole length of the domain: a band of 1e-6·Φ as for the fuzzy SMC would need ~10⁸ boxes.)
    box_tol : float, optional
        Smallest box side before a box is reported undecided [-]; default 1e-3·origin_tol.
    max_boxes : int
        Budget of boxes; when exhausted the remaining boxes make the verdict undecided. 8·10⁶ (was 2·10⁶): the
        boxes along the anti-diagonal must be narrower than the band, and a P(I+D) synthesised for an identified
        box (docs/vehicle.md's chain, issue 25) needed 7.9·10⁶ to decide — ≈ 20 s; the default designs decide
        with far fewer (a budget only bounds the work of an undecided case).
    margin : float
        The relative margin to prove, r ≥ ``margin`` ≥ 0 [-] (see :func:`certify_fsmc`).
    slope_test : bool
        Decide the boxes the enclosure leaves open by the mean-value form of (1 + m)τ_smc − τ_fuzzy
        (:mod:`.monotone`; needs min implication, max aggregation and ``smc.slope_range``). False: the
        enclosure alone, as before issue 23's fourth round (the same verdicts, ≈ 30 times the boxes).
    """
    if not margin >= 0:
        raise ParameterError(f"certify_fpd: margin must be ≥ 0, got {margin}")
    fpd = getattr(fpd, "law", fpd)  # a SteerController: its law
    system: FuzzySystem = fpd.system
    ns = float(fpd.input_scale)
    g = float(fpd.output_scale)
    origin_tol = 1e-2 * float(smc.boundary_layer) / ns if origin_tol is None else float(origin_tol)
    box_tol = 1e-3 * origin_tol if box_tol is None else float(box_tol)

    def fuzzy(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return g * system.evaluate(x)[:, 0]

    def law(s_hat: NDArray[np.float64]) -> NDArray[np.float64]:
        return smc.torque(ns * s_hat)

    (l1, h1), (l2, h2) = domain
    # Initial boxes: the cells between the input terms' vertices.
    cuts = []
    for i, (lo, hi) in enumerate(domain):
        v = system.compiled.in_p[i, : system.inputs[i].n_terms].ravel()
        cuts.append(np.unique(np.concatenate(([lo, hi], v[(v > lo) & (v < hi)]))))
    g1, g2 = np.meshgrid(np.arange(cuts[0].size - 1), np.arange(cuts[1].size - 1), indexing="ij")
    boxes = np.stack(
        (cuts[0][g1.ravel()], cuts[0][g1.ravel() + 1], cuts[1][g2.ravel()], cuts[1][g2.ravel() + 1]), axis=1
    )
    dom = {
        "x1": [l1, h1],
        "x2": [l2, h2],
        "surface_scale_rad_per_s": ns,
        "margin": float(margin),
        "origin_tol": float(origin_tol),
        "origin": f"|x1 + x2| < {origin_tol:.3g} excluded (both sides vanish on the anti-diagonal)",
    }
    test = None
    if slope_test and hasattr(smc, "slope_range") and supports_slopes(system):
        def law_slope(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
            d_lo, d_hi = smc.slope_range(ns * a, ns * b)
            return ns * d_lo, ns * d_hi

        test = _SlopeTest(system, g, law, law_slope, float(margin), origin_tol)
    return _branch_and_bound_2d(boxes, fuzzy, law, system, g=g, origin_tol=origin_tol, box_tol=box_tol,
                                max_boxes=max_boxes, condition=Condition.EQ14, dom=dom, margin=float(margin),
                                slope_test=test)


class _SlopeTest:
    """Eq. (14) on boxes the enclosure leaves open: φ = σ(τ_fuzzy − (1 + m)τ_smc) ≥ 0 by :mod:`.monotone`."""

    def __init__(self, system, g, law, law_slope, margin, origin_tol):
        self.system, self.g, self.law, self.law_slope = system, g, law, law_slope
        self.c, self.tol = 1.0 + margin, origin_tol
        self.width = float(system.compiled.out_rng[0, 1] - system.compiled.out_rng[0, 0])

    def __call__(self, bx: NDArray[np.float64], positive: NDArray[np.bool_], s_lo: NDArray[np.float64],
                 s_hi: NDArray[np.float64], centroid: tuple[NDArray[np.float64], NDArray[np.float64]]
                 ) -> NDArray[np.float64]:
        """φ's lower bound over the part of each box outside the band (decided where ≥ 0); ``centroid`` the
        enclosure of the output over the boxes."""
        lo, hi = bx[:, [0, 2]], bx[:, [1, 3]]
        u_lo, u_hi = slopes(self.system, lo, hi, centroid=centroid)
        d_lo, d_hi = self.law_slope(s_lo, s_hi)
        sign = np.where(positive, 1.0, -1.0)
        f_lo = self.g * u_lo[:, 0, :] - self.c * d_hi[:, None]
        f_hi = self.g * u_hi[:, 0, :] - self.c * d_lo[:, None]
        p_lo = np.where(positive[:, None], f_lo, -f_hi)
        p_hi = np.where(positive[:, None], f_hi, -f_lo)
        v, loss = corner_lower(p_lo, p_hi, lo, hi)
        edge = np.flatnonzero(~np.where(positive, s_lo >= self.tol, s_hi <= -self.tol))  # boxes reaching the band
        if edge.size:
            v[edge], loss[edge] = edge_lower(p_lo[edge], p_hi[edge], lo[edge], hi[edge], side=sign[edge],
                                             edge=self.tol)
        law_v = self.c * self.law(v.sum(axis=1))
        tau_v = self.g * self.system.evaluate(v)[:, 0]
        slack = _ROUND * (self.g * self.width + np.abs(law_v))
        return sign * (tau_v - law_v) + loss - slack


def _branch_and_bound_2d(boxes, fuzzy, law, system, *, g, origin_tol, box_tol, max_boxes, condition, dom, margin,
                         slope_test=None):
    """Eq. (14) over boxes (x1_lo, x1_hi, x2_lo, x2_hi) (:func:`certify_fpd`); ``slope_test`` for the boxes the
    enclosure leaves open (:class:`_SlopeTest`)."""
    best_r, best_x, lower, n_boxes = np.inf, (0.0, 0.0), np.inf, 0
    while boxes.size:
        n_boxes += boxes.shape[0]
        s_lo = boxes[:, 0] + boxes[:, 2]
        s_hi = boxes[:, 1] + boxes[:, 3]
        inside_band = (s_lo > -origin_tol) & (s_hi < origin_tol)
        boxes, s_lo, s_hi = boxes[~inside_band], s_lo[~inside_band], s_hi[~inside_band]
        if boxes.size == 0:
            break
        mid = np.stack((0.5 * (boxes[:, 0] + boxes[:, 1]), 0.5 * (boxes[:, 2] + boxes[:, 3])), axis=1)
        s_mid = mid.sum(axis=1)
        valid = np.abs(s_mid) >= origin_tol
        if valid.any():
            r_mid = margin_2d(fuzzy, law, mid[valid])
            k = int(np.argmin(r_mid))
            if r_mid[k] < best_r:
                best_r, best_x = r_mid[k], tuple(mid[valid][k])
            if r_mid[k] < margin - _ROUND:
                return _finish((best_r, best_x, lower, n_boxes), condition, Verdict.VIOLATED, dom,
                               "2-D branch and bound: exact point evaluation found a violation", witness=mid[valid][k])
        # A box whose part outside the band lies on one side of it is decided against the law on that part.
        pos_side = (s_lo > -origin_tol) & (s_hi >= origin_tol)
        neg_side = (s_hi < origin_tol) & (s_lo <= -origin_tol)
        one_side = pos_side | neg_side
        done = np.zeros(boxes.shape[0], dtype=bool)
        if one_side.any():
            bx = boxes[one_side]
            f_lo, f_hi = enclose(system, bx[:, [0, 2]], bx[:, [1, 3]])
            positive = pos_side[one_side]
            sa = np.where(positive, np.maximum(s_lo[one_side], origin_tol), s_lo[one_side])
            sb = np.where(positive, s_hi[one_side], np.minimum(s_hi[one_side], -origin_tol))
            r_lo = _box_margin_lower(g * f_lo[:, 0], g * f_hi[:, 0], law(sa), law(sb), positive)
            ok = r_lo >= margin
            if slope_test is not None and not ok.all():
                j = np.flatnonzero(~ok)
                phi_lo = slope_test(bx[j], positive[j], s_lo[one_side][j], s_hi[one_side][j], (f_lo[j], f_hi[j]))
                good = phi_lo >= 0
                r_lo[j[good]] = margin + phi_lo[good] / np.abs(law(sb[j[good]]))
                ok[j[good]] = True
            if ok.any():
                lower = min(lower, float(r_lo[ok].min()))
            done[np.flatnonzero(one_side)[ok]] = True
        rest = boxes[~done]
        if rest.size == 0:
            break
        w1, w2 = rest[:, 1] - rest[:, 0], rest[:, 3] - rest[:, 2]
        if (np.maximum(w1, w2) < box_tol).any() or n_boxes > max_boxes:
            j = int(np.argmin(np.maximum(w1, w2)))
            und = ((float(rest[j, 0]), float(rest[j, 1])), (float(rest[j, 2]), float(rest[j, 3])))
            return _finish((best_r, best_x, lower, n_boxes), condition, Verdict.UNDECIDED, dom,
                           "2-D branch and bound stopped by box_tol / max_boxes", undecided=und)
        split1 = w1 >= w2
        m1 = 0.5 * (rest[:, 0] + rest[:, 1])
        m2 = 0.5 * (rest[:, 2] + rest[:, 3])
        left = rest.copy()
        right = rest.copy()
        left[split1, 1] = m1[split1]
        right[split1, 0] = m1[split1]
        left[~split1, 3] = m2[~split1]
        right[~split1, 2] = m2[~split1]
        boxes = np.vstack((left, right))
    return _finish((best_r, best_x, lower, n_boxes), condition, Verdict.HOLDS, dom,
                   "2-D branch and bound with interval enclosures of the exact centroid"
                   + ("" if slope_test is None else " and mean-value bounds on its slope enclosure") + " (sound)")
