"""Export a designed steer controller as C99: ``NAME.h``, ``NAME.c`` (the library) and ``NAME_cli.c``.

:func:`export_controller_c` takes the *object* that is simulated and certified — a
:class:`~stablefuzzy.controllers.steer.SteerController` (any law: the SMC's
:class:`~stablefuzzy.controllers.laws.SwitchingLaw` in closed form, a
:class:`~stablefuzzy.controllers.laws.FuzzySMCLaw` or :class:`~stablefuzzy.controllers.laws.FuzzyPDLaw` through
the fuzzy engine's C of :mod:`stablefuzzy.io._c_fuzzy`; integral action with its anti-windup; the
computed-torque feed-forward) or a :class:`~stablefuzzy.controllers.pid.SteerPID` — and writes one
``int NAME_step(NAME_state *s, const real meas[4], const real ref[6], real volt[2])``: the whole sampled-data
law of ``step`` (surface, scaling, law, feed-forward, integral action, the steer motor's inverse and its limit,
the drive speed loop), operation by operation in the order NumPy evaluates them, and ``NAME_reset`` (the state
struct is ``reset(1)`` field by field). Columns: :data:`~stablefuzzy.interop.control.MEASUREMENT_NAMES` then
:data:`~stablefuzzy.interop.control.REFERENCE_NAMES` (``x γ v ω`` and ``x_d γ_d v_d ω_d a_d α_d``).

Single precision: the error is **measured** at export, as for a fuzzy system (:mod:`stablefuzzy.io.c_export`):
:data:`BOUND_RUNS` runs of :data:`BOUND_STEPS` steps, every row random over :data:`BOUND_DOMAIN`, through the C
(one process, ``reset`` between runs) and through ``controller.step`` (the runs as one batch); the stated
``NAME_ERROR_BOUND`` (a fraction of each channel's command range 2 u_max) is twice the largest error seen.
See ``docs/deploy.md``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from string import Template
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.actuation import SpeedLoop
from stablefuzzy.controllers.base import Controller, Measurement
from stablefuzzy.controllers.laws import ClosedFormLaw, FuzzyLaw
from stablefuzzy.controllers.pid import SteerPID
from stablefuzzy.controllers.steer import FRICTION_ESTIMATE_BAND, SteerController
from stablefuzzy.errors import ExportError
from stablefuzzy.io._c_fuzzy import PRECISIONS, Precision, c_identifier, engine_source, system_tables, template
from stablefuzzy.io.c_export import (
    BOUND_FACTOR,
    BOUND_SEED,
    CExport,
    cli_source,
    format_rows,
    generator_version,
    parse_rows,
    run_program,
    scratch_program,
    stated_bound,
    write_files,
)
from stablefuzzy.references import Reference

__all__ = ["BOUND_DOMAIN", "ExportableController", "command_range", "export_controller_c", "python_voltages",
           "random_runs"]

ExportableController = SteerController | SteerPID

#: Single-precision measurement: runs × steps (10⁵ rows), each row drawn independently.
BOUND_RUNS = 50
BOUND_STEPS = 2000
#: Where the measurement's rows are drawn: (column, low, high); e = γ_d − γ, ė = ω_d − ω and v_d − v are drawn
#: and γ, ω, v follow. |λe| ≤ 1.5, |ė| ≤ 1 rad/s span the fuzzy laws' normalised box past its edges (clipping
#: and saturation are exercised) and |v_d − v| ≤ 0.6 m/s keeps the speed loop in and out of its limit.
BOUND_DOMAIN: tuple[tuple[str, float, float], ...] = (
    ("x", 0.0, 20.0), ("x_d", 0.0, 20.0), ("gamma_d", -0.4, 0.4), ("e", -0.3, 0.3), ("omega_d", -1.0, 1.0),
    ("edot", -1.0, 1.0), ("v_d", 0.5, 1.5), ("v_error", -0.6, 0.6), ("a_d", -1.0, 1.0), ("alpha_d", -1.0, 1.0),
)


def command_range(controller: ExportableController) -> NDArray[np.float64]:
    """(drive, steer) width of the command range 2 u_max [V]: what a voltage error is a fraction of."""
    steer = controller.voltage_limit if isinstance(controller, SteerPID) else controller.actuator.motor.command_limit
    return 2.0 * np.array([controller.drive.voltage_limit, steer])


def python_voltages(controller: ExportableController, rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """``controller.step`` over ``rows`` (runs, steps, 10) of ``meas ref`` columns, each run from ``reset``:
    the voltages (runs, steps, 2) [V] (the runs are one batch)."""
    runs, steps = rows.shape[:2]
    state: Any = controller.reset(runs)
    out = np.empty((runs, steps, 2))
    for k in range(steps):
        row = rows[:, k]
        y = Measurement(row[:, [0, 1]], row[:, [2, 3]])
        r = Reference(row[:, [4, 5]], row[:, [6, 7]], row[:, [8, 9]])
        out[:, k], state = controller.step(state, k * controller.control_period, y, r)
    return out


def random_runs(runs: int, steps: int, seed: int) -> NDArray[np.float64]:
    """(runs, steps, 10) rows of ``meas ref`` columns drawn over :data:`BOUND_DOMAIN`."""
    rng = np.random.default_rng(seed)
    d = {name: rng.uniform(lo, hi, (runs, steps)) for name, lo, hi in BOUND_DOMAIN}
    gamma, omega, v = d["gamma_d"] - d["e"], d["omega_d"] - d["edot"], d["v_d"] - d["v_error"]
    return np.stack([d["x"], gamma, v, omega, d["x_d"], d["gamma_d"], d["v_d"], d["omega_d"], d["a_d"],
                     d["alpha_d"]], axis=-1)


def _initialisers(values: Mapping[str, float], prec: Precision) -> str:
    return ",\n".join(f"    .{k} = {prec.literal(v)}" for k, v in values.items())


def _drive_params(loop: SpeedLoop, prec: Precision) -> str:
    return _initialisers({"feedforward": loop.feedforward, "reference_speed": loop.reference_speed,
                          "kp": loop.kp, "ki": loop.ki, "voltage_limit": loop.voltage_limit,
                          "control_period": loop.control_period}, prec)


_FUZZY_EVAL = ("        rc = sf_eval(&${name}_law, x, y);\n"
               "        tau = P->output_scale * y[0];\n    }\n")


def _law_block(c: SteerController) -> tuple[str, dict[str, float], str]:
    """(C block setting ``tau`` from e, de and the state; its constants; header lines) for the law: a closed-form
    law writes its own expression (``c_code``), a fuzzy law evaluates its system at its wiring's inputs."""
    law, lam = c.law, c.lambda_
    if law.system is None:
        if not isinstance(law, ClosedFormLaw):
            raise TypeError(f"export_controller_c: a law without a fuzzy system must be a ClosedFormLaw, got "
                            f"{type(law).__name__}")
        expr, values, what = law.c_code()
        code = (f"    {{ /* {type(law).__name__}.torque */\n"
                "        sf_real s_bar = de + P->lambda * e; /* eq. (10) */\n"
                f"        tau = {expr};\n    }}\n")
        doc = (f" *   {what},\n *   s_bar = edot + lambda e, e = gamma_d - gamma, edot = omega_d - omega; "
               f"lambda = {lam!r} 1/s.")
        return code, values, doc
    if not isinstance(law, FuzzyLaw):
        raise TypeError(f"export_controller_c: a law with a fuzzy system must be a FuzzyLaw (output_scale), got "
                        f"{type(law).__name__}")
    wiring, n, system = law.wiring, law.n_inputs, law.system
    scale, gain = float(law.input_scale), float(law.output_scale)
    lines = wiring.c_lines(normalise_surface=not wiring.normalised)
    code = (f"    {{ /* {type(law).__name__}.torque at its wiring '{wiring.name}': G u(x) */\n"
            f"        sf_real x[{n}], y[1];\n" + lines + _FUZZY_EVAL)
    inputs = ", ".join(i.text for i in wiring.inputs) if wiring.normalised else "s_bar / N"
    doc = (f" *   {type(law).__name__}: tau = G u({inputs}) [N m], s_bar = edot + lambda e, e = gamma_d - gamma,\n"
           f" *   edot = omega_d - omega; u the Mamdani system '{system.name}' ({len(system.rules)} rules, exact "
           f"centroid);\n *   N = {scale!r} rad/s, G = {gain!r} N m, lambda = {lam!r} 1/s.")
    return code, {"input_scale": scale, "output_scale": gain}, doc


_FEEDFORWARD = """    { /* computed_torque: steer row of M^u + Q^ (eq. (3)), u = acc_d + Lambda (vel_d - vel) */
        sf_real v = meas[2], w = meas[3];
        sf_real u_drive = ref[4] + P->ff_lambda_drive * (ref[2] - v);
        sf_real u_steer = ref[5] + P->lambda * (ref[3] - w);
        sf_real z = v / P->ff_blend_speed, z2 = z * z;
        sf_real b = z2 < SF_C(1.0) ? (SF_C(1.0) - z2) * (SF_C(1.0) - z2) : SF_C(0.0); /* standstill_weight */
        sf_real tsf = P->ff_friction_rolling * (SF_C(1.0) - b) + P->ff_friction_standstill * b;
        tau = tau + (P->ff_coupling * u_drive + P->ff_steer_inertia * u_steer + P->ff_cs1 * w * w
                     + P->ff_cs2 * v * w + tsf * sf_clip(w / P->ff_band, SF_C(-1.0), SF_C(1.0)));
    }
"""

_STEER_INTEGRAL = """    { /* integral action: frozen while volt[1] saturates the way e_hat pushes; |k_i I| <= 1 */
        sf_real e_hat = P->lambda * e / P->input_scale; /* the integrand I' = e_hat */
        int saturated = SF_FABS(volt[1]) >= P->command_limit && sf_sign(volt[1]) == sf_sign(e_hat);
        sf_real next = saturated ? s->steer_integral : s->steer_integral + e_hat * P->control_period;
        s->steer_integral = sf_clip(next, -P->integral_bound, P->integral_bound);
    }
"""


def _steer_parts(c: SteerController) -> tuple[dict[str, Any], str, Any]:
    """Template fields of controller_steer.c, the header's law lines, and the law's FuzzySystem (or None)."""
    m = c.actuator.motor
    law_code, law_values, doc = _law_block(c)
    values: dict[str, float] = {
        "lambda": c.lambda_, "integral_gain": c.integral_gain,
        "integral_bound": 1.0 / c.integral_gain if c.integral_gain > 0 else 0.0,
        "control_period": c.control_period,
        "eta_n_kt": m.efficiency * m.gear_ratio * m.torque_constant,  # as SteerMotorInverse.voltage groups them
        "resistance": m.resistance, "kb_n": m.back_emf_constant * m.gear_ratio, "amplifier_gain": m.amplifier_gain,
        "command_limit": m.command_limit, "ff_lambda_drive": float(c.sliding_lambda[0]), "ff_coupling": 0.0,
        "ff_steer_inertia": 0.0, "ff_cs1": 0.0, "ff_cs2": 0.0, "ff_friction_rolling": 0.0,
        "ff_friction_standstill": 0.0, "ff_blend_speed": 1.0, "ff_band": FRICTION_ESTIMATE_BAND,
    } | law_values
    ff = c.feedforward
    if ff is not None:
        values |= {"ff_coupling": ff.coupling_inertia, "ff_steer_inertia": ff.steer_inertia, "ff_cs1": ff.cs1,
                   "ff_cs2": ff.cs2, "ff_friction_rolling": ff.steer_friction_rolling,
                   "ff_friction_standstill": ff.steer_friction_standstill, "ff_blend_speed": ff.friction_blend_speed}
        doc += ("\n *   plus the computed-torque feed-forward, steer row of M^u + Q^ of eq. (3) on the nominal vehicle,"
                "\n *   u = theta_dd_d + Lambda (theta_d_d - theta_d), friction estimate through "
                f"sat(omega / {FRICTION_ESTIMATE_BAND:g}).")
    if c.integral_gain > 0:
        doc += (f"\n *   integral action, k_i = {c.integral_gain!r} 1/s: I' = I + Ts lambda e/N_s unless the steer "
                "command is saturated\n *   in the direction lambda e/N_s pushes (conditional integration); "
                "clamped to |k_i I| <= 1.")
    doc += (f"\n *   steer voltage: (R tau/(eta n Kt) + Kb n omega)/G on the nominal servo (R = {m.resistance!r} ohm,"
            f"\n *   eta n Kt = {values['eta_n_kt']!r} N m/A, Kb n = {values['kb_n']!r} V s/rad, G = "
            f"{m.amplifier_gain!r}), clipped to +-{m.command_limit!r} V.")
    law_fields = "".join(f"    sf_real {k}; /* the law's constant ({type(c.law).__name__}) */\n" for k in law_values)
    fields = {"law_block": law_code, "law_fields": law_fields,
              "feedforward_block": _FEEDFORWARD if ff is not None else "",
              "integral_block": _STEER_INTEGRAL if c.integral_gain > 0 else "", "values": values}
    system = c.law.system
    return fields, doc, system


def _pid_parts(c: SteerPID) -> tuple[dict[str, Any], str]:
    values = {"kp": c.kp, "ki": c.ki, "kd": c.kd,
              "filter_gain": c.control_period / (c.derivative_filter + c.control_period),
              "ki_tt": c.ki * c.tracking_time, "control_period": c.control_period, "voltage_limit": c.voltage_limit}
    integral = ("    s->integral = s->integral + P->control_period * (e + (u - raw) / P->ki_tt); /* back-calc. */\n"
                if c.ki != 0 else "")
    doc = (f" *   {c.kind}: u = kp e + ki I + kd (omega_d - omega_f) clipped to +-{c.voltage_limit!r} V, "
           "e = gamma_d - gamma;"
           f"\n *   omega_f' = omega_f + a (omega - omega_f), a = Ts/(T_f + Ts), T_f = {c.derivative_filter!r} s;"
           f" I' = I + Ts (e + (u_sat - u)/(ki T_t)),\n *   T_t = {c.tracking_time!r} s; kp = {c.kp!r} V/rad, "
           f"ki = {c.ki!r} V/(rad s), kd = {c.kd!r} V s/rad.")
    return {"integral_block": integral, "values": values}, doc


#: The header's lines where no certificate or design is given.
_NO_CERTIFICATE = (" *   none given (stablefuzzy.provenance.header_texts writes what is proven of it; "
                   "stablefuzzy export c --controller does).")
_NO_DESIGN = "not given (exported from the object)."


def _texts(c: ExportableController, ident: str, prec: Precision, info: dict[str, Any],
           bound: tuple[float, float, int] | None) -> dict[str, str]:
    """The three files' texts."""
    __version__ = generator_version()
    upper = ident.upper()
    if isinstance(c, SteerPID):
        fields, law_doc = _pid_parts(c)
        system, body = None, "controller_pid.c"
        state = ("    ${real} integral; /* integral of e dt [rad s] (PIDState.integral) */\n"
                 "    ${real} rate; /* filtered steer rate [rad/s] (PIDState.rate) */\n")
    else:
        fields, law_doc, system = _steer_parts(c)
        body = "controller_steer.c"
        state = "    ${real} steer_integral; /* integral of e_hat dt [s] (SteerState.integral; 0 without it) */\n"
    state += "    ${real} speed_integral; /* integral of v_d - v dt [m] (the drive loop's SpeedState) */"
    values = fields.pop("values")
    common = {"name": ident, "upper": upper, "class_name": type(c).__name__, "version": __version__,
              "real": prec.ctype}
    head = (f"/* {ident}.c - steer controller '{info['title']}' as C99, generated by stablefuzzy {__version__}. "
            f"Do not edit.\n * Interface and documentation: {ident}.h. Only <math.h>; no allocation, no mutable "
            f'global state. */\n#include <math.h>\n\n#include "{ident}.h"\n\n')
    engine = prec.preamble() if system is None else (
        engine_source(prec, [system]) + "\n" + system_tables(system, f"{ident}_law", prec))
    params = {"pid_params" if isinstance(c, SteerPID) else "steer_params": _initialisers(values, prec),
              "drive_params": _drive_params(c.drive, prec)}
    fields = {k: Template(v).substitute(name=ident) for k, v in fields.items()}
    source = (head + engine + "\n" + Template(template("controller_common.c")).substitute(common)
              + Template(template(body)).substitute(common, **params, **fields))
    header = Template(template("controller.h")).substitute(
        common, title=info["title"], regenerate=info["source"], ts=repr(float(c.control_period)), law_doc=law_doc,
        ff_only=" (read by the computed torque only)" if getattr(c, "feedforward", None) is not None
        else " (unused by this law)",
        drive_limit=repr(c.drive.voltage_limit), steer_limit=repr(float(command_range(c)[1] / 2)),
        certificate_doc=info["certificate"] or _NO_CERTIFICATE, spec_doc=info["design"] or _NO_DESIGN,
        precision_doc=_precision_doc(prec, upper, bound), bound_macro=_bound_macro(upper, bound), guard=f"{upper}_H",
        state_fields=Template(state).substitute(real=prec.ctype))
    cli = cli_source("controller_cli.c", **common)
    return {f"{ident}.h": header, f"{ident}.c": source, f"{ident}_cli.c": cli}


def _precision_doc(prec: Precision, upper: str, bound: tuple[float, float, int] | None) -> str:
    if bound is None:
        return ("double (IEEE binary64); agrees with the Python controller up to rounding (the tests: <= 1e-12 of"
                "\n * the command range).")
    measured, _, rows = bound
    return (f"float (IEEE binary32), state included. Measured against the Python controller on {rows} random rows"
            f"\n * (runs of {BOUND_STEPS} steps): max |error| = {measured:.3g} of the command range 2 u_max; "
            "stated bound"
            f"\n * {upper}_ERROR_BOUND = {BOUND_FACTOR:g} x that.")


def _bound_macro(upper: str, bound: tuple[float, float, int] | None) -> str:
    if bound is None:
        return ""
    return (f"/* Single-precision error bound, a fraction of each channel's command range 2 u_max (measured, x"
            f"{BOUND_FACTOR:g}). */\n#define {upper}_ERROR_BOUND {bound[1]!r}\n")


def _measure_single(c: ExportableController, ident: str, texts: dict[str, str], cc: str | None) -> float:
    """Largest |C − Python| voltage error of the single-precision files over random runs, / command range."""
    rows = random_runs(BOUND_RUNS, BOUND_STEPS, BOUND_SEED)
    with scratch_program(texts, ident, cc, why="--precision single") as exe:
        text = "reset\n".join(format_rows(run) for run in rows)
        got = parse_rows(run_program(exe, text), 2).reshape(BOUND_RUNS, BOUND_STEPS, 2)
    err = np.abs(got - python_voltages(c, rows)) / command_range(c)
    return float(np.max(err))


def export_controller_c(
    controller: Controller,
    out_dir: str | os.PathLike[str],
    *,
    name: str,
    precision: str = "double",
    certificate_text: str | None = None,
    design_text: str | None = None,
    title: str | None = None,
    source: str | None = None,
    cc: str | None = None,
) -> CExport:
    """Write ``NAME.h``, ``NAME.c`` and ``NAME_cli.c`` of ``controller`` into ``out_dir`` (module docstring).

    Parameters
    ----------
    controller : SteerController or SteerPID
        The designed controller (any law; integral action; computed-torque feed-forward); any other
        controller is refused.
    out_dir : path
        Directory (created if missing).
    name : str
        C prefix and file stem (the suite's name of the controller), made a C identifier.
    precision : {"double", "single"}
        The C type. ``"single"`` compiles and measures its error bound (needs a C compiler).
    certificate_text : str, optional
        What is proven of it, as the header's comment lines (`` *   …``):
        :func:`stablefuzzy.provenance.header_texts` writes them from its certificates (eq. (12)/(14) and
        Theorem S); this module only prints them, it does not read certificates.
    design_text : str, optional
        What it was designed for, one comment paragraph (:func:`stablefuzzy.provenance.header_texts`).
    title : str, optional
        What the header calls it (default: ``name``).
    source : str, optional
        How to regenerate the files, for the header (default: this function).
    cc : str, optional
        C compiler for the single-precision measurement (default ``$CC`` or ``cc``).

    Raises
    ------
    ExportError
        Not a SteerController / SteerPID, its fuzzy law does not qualify for the C engine, an unknown
        precision, or no compiler for ``"single"``.
    """
    if not isinstance(controller, SteerController | SteerPID):
        raise ExportError(f"export_controller_c: {type(controller).__name__} is not a SteerController or SteerPID")
    if precision not in PRECISIONS:
        raise ExportError(f"precision must be one of {tuple(PRECISIONS)}, got {precision!r}")
    prec = PRECISIONS[precision]
    ident = c_identifier(name)
    flag = "" if prec.name == "double" else f", precision {prec.name!r}"
    info = {"title": title or name, "certificate": certificate_text, "design": design_text,
            "source": source or f"stablefuzzy.io.c_controller.export_controller_c (name {name!r}{flag})"}
    texts = _texts(controller, ident, prec, info, None)
    measured = stated = None
    if prec.name == "single":
        measured = _measure_single(controller, ident, texts, cc)
        if not math.isfinite(measured):
            raise ExportError(f"export_controller_c: the single-precision error of {name!r} is not finite")
        stated = stated_bound(measured)
        texts = _texts(controller, ident, prec, info, (measured, stated, BOUND_RUNS * BOUND_STEPS))
    paths = write_files(out_dir, texts)
    return CExport(ident, paths[f"{ident}.h"], paths[f"{ident}.c"], paths[f"{ident}_cli.c"], prec.name,
                   measured, stated)
