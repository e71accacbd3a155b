"""Typed certified regions (issue 24): what each certificate proves its claim on, as an object that can test a
recorded trajectory, instead of a dict whose shape a reader has to guess from its keys.

* :class:`PolytopeRegion` — eq. (12)/(14): |c_e·e + c_ė·ė (+ c_z·∫e)| ≤ bound for every constraint
  (:func:`stablefuzzy.regions.certified_region`);
* :class:`EllipsoidRegion` — Theorem S by S1: V = xᵀPx ≤ c_max over x = (e, ė, i) [+ z] [+ held pair];
* :class:`BoxRegion` — Theorem S by S2: the initial box |xⱼ| ≤ hⱼ from which the guarantee holds.

Each has ``contains(e, edot, current)`` on recorded (batch, n_time) signals (False where a sample is not
finite), ``finite(e, edot, current)`` (the samples it can judge), ``text`` and ``to_dict()`` (the certificate's
dict, unchanged: ``certificates.json`` is what it was). The certificate that proved it builds it
(:meth:`~stablefuzzy.stability.certificate.Certificate.typed_region`,
:meth:`~stablefuzzy.stability.sampled.SampledCertificate.typed_region`); only the recorded components are
tested (∫e, z and a held pair are not recorded: for those the test is the necessary condition).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoxRegion", "EllipsoidRegion", "PolytopeRegion", "Region"]

Signals = NDArray[np.float64]


class Region(Protocol):
    """A certified region of the steer error state, in physical units."""

    @property
    def text(self) -> str:
        """The region in words."""
        ...

    def finite(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """The samples the region can judge (the signals it reads are finite)."""
        ...

    def contains(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """Which samples lie in the region (False where not :meth:`finite`)."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """The certificate's region dict."""
        ...


@dataclass(frozen=True, slots=True)
class _FromDict:
    """A region held as the certificate's dict (``data``): its words and the dict itself."""

    data: Mapping[str, Any]

    @property
    def text(self) -> str:
        """The region in words."""
        return str(self.data.get("text", ""))

    def to_dict(self) -> dict[str, Any]:
        """The certificate's region dict."""
        return dict(self.data)


@dataclass(frozen=True, slots=True)
class PolytopeRegion(_FromDict):
    """Eq. (12)/(14): every constraint |Σ coefficients·(e, ė) | ≤ bound; ∫e constraints are not recorded."""

    def finite(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """The samples with a finite e and ė."""
        return np.isfinite(e) & np.isfinite(edot)

    def contains(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """Every constraint without ∫e at every sample."""
        inside = self.finite(e, edot, current)
        for row in self.data["constraints"]:
            coef = row["coefficients"]
            if coef.get("integral_e"):
                continue
            inside &= np.abs(coef.get("e", 0.0) * e + coef.get("edot", 0.0) * edot) <= row["bound"]
        return inside


@dataclass(frozen=True, slots=True)
class EllipsoidRegion(_FromDict):
    """Theorem S by S1: V = xᵀPx ≤ c_max, tested on the (e, ė, i) projection xᵀQx ≤ c_max, Q = ((P⁻¹)₁₁)⁻¹."""

    def _v(self, e: Signals, edot: Signals, current: Signals) -> Signals:
        p_inv = np.linalg.inv(np.asarray(self.data["lyapunov_matrix"], dtype=np.float64))
        idx = [list(self.data["state_names"]).index(n) for n in ("e", "edot", "i")]
        q = np.linalg.inv(p_inv[np.ix_(idx, idx)])
        x = np.stack((e, edot, current), axis=-1)
        return np.asarray(np.einsum("bti,ij,btj->bt", x, q, x), dtype=np.float64)

    def finite(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """The samples with a finite V."""
        return np.isfinite(self._v(e, edot, current))

    def contains(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """V ≤ c_max on the projection."""
        v = self._v(e, edot, current)
        return np.isfinite(v) & (v <= float(self.data["lyapunov_level"]))


@dataclass(frozen=True, slots=True)
class BoxRegion(_FromDict):
    """Theorem S by S2: the initial box |e| ≤ h_e, |ė| ≤ h_ė, |i| ≤ h_i (z and a held pair not recorded)."""

    def finite(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """The samples with finite e, ė and i."""
        return np.isfinite(e) & np.isfinite(edot) & np.isfinite(current)

    def contains(self, e: Signals, edot: Signals, current: Signals) -> NDArray[np.bool_]:
        """Inside the box."""
        box = self.data["initial_box"]
        return (self.finite(e, edot, current) & (np.abs(e) <= box["e"]) & (np.abs(edot) <= box["edot"])
                & (np.abs(current) <= box["i"]))
