"""What the generated C of a designed controller says about itself: its certificates and its design.

:func:`~stablefuzzy.io.c_controller.export_controller_c` prints these texts in its header; they are written here,
above the certificates and the suite, so that the exporter (``io``) reads no certificate itself (issue 24).
"""

from __future__ import annotations

import dataclasses

from stablefuzzy.stability import Certificate, SampledCertificate
from stablefuzzy.suite import DesignSpec

__all__ = ["header_texts"]


def header_texts(*, certificate: Certificate | None = None, sampled: SampledCertificate | None = None,
                 spec: DesignSpec | None = None) -> dict[str, str | None]:
    """``certificate_text`` and ``design_text`` for :func:`~stablefuzzy.io.c_controller.export_controller_c`:
    the law's eq. (12)/(14) certificate (verdict, proven margin, domain, actuator region) and the loop's
    sampled-data certificate (Theorem S: verdict, band, region), and the DesignSpec it was designed for."""
    return {"certificate_text": _certificate_doc(certificate) + "\n" + _sampled_doc(sampled),
            "design_text": None if spec is None else _spec_doc(spec)}


def _certificate_doc(cert: Certificate | None) -> str:
    if cert is None:
        return " *   none: this controller's law has no fuzzy stability condition (or none was given) to certify."
    region = cert.actuator_region
    domain = "; ".join(f"{k} {v}" for k, v in cert.domain.items())
    lines = [f"condition {cert.condition.value}, verdict {cert.verdict.value.upper()}",
             f"proven margin (certified lower bound over every box) {cert.certified_lower_bound!r}",
             f"smallest margin at exactly evaluated points {cert.min_margin!r}",
             f"domain: {domain}", f"method: {cert.method} ({cert.n_boxes} boxes)"]
    if region is not None:
        lines.append(f"actuator region: {region['region']} (torque capacity {region['torque_capacity_nm']!r} N m)")
    return "\n".join(f" *   {line}" for line in lines)


def _sampled_doc(cert: SampledCertificate | None) -> str:
    """The sampled-data verdict (Theorem S) of the loop this code runs, for the header."""
    if cert is None:
        return " *   sampled-data certificate (Theorem S): not given (certify_sampled; stablefuzzy export c adds it)."
    band = f", ultimate band |s_bar| <= {cert.band!r} rad/s" if cert.holds else ""
    where = cert.region.get("text") or cert.method
    return (f" *   sampled-data certificate (Theorem S) at Ts = {cert.period!r} s: verdict {cert.verdict.value.upper()}"
            f"{band}\n *   ({where})")


def _spec_doc(spec: DesignSpec) -> str:
    parts = [f"{f.name}={getattr(spec, f.name)!r}" for f in dataclasses.fields(spec) if f.name != "envelope"]
    env = ", ".join(f"{f.name}={getattr(spec.envelope, f.name)!r}" for f in dataclasses.fields(spec.envelope))
    text = "DesignSpec(" + ", ".join(parts) + f"), envelope ({env})."
    words, lines, line = text.split(" "), [], ""
    for w in words:
        if len(line) + len(w) > 104:
            lines.append(line.rstrip())
            line = ""
        line += w + " "
    return "\n *   ".join([*lines, line.rstrip()])
