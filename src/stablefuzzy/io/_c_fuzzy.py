"""C99 source of a fuzzy system: the engine (one template) and the system's constant tables.

The generated C runs the algorithm of :mod:`stablefuzzy.fuzzy` — the same memberships (MATLAB's conventions,
edge cases included), operators, clipping, no-fire policy and, for Mamdani systems, the exact closed-form
centroid of :mod:`stablefuzzy.fuzzy._pl_kernel` (implied trapezoids; ``max`` as the upper envelope with its
pairwise crossings, ``sum`` edge by edge, ``probor`` by Gauss–Legendre with enough nodes to be exact).

Two pieces, so that a controller export can reuse them (``docs/deploy.md``):

- :func:`engine_source` — typedef ``sf_real``, the math macros, the scratch sizes ``SF_MAX_*`` (the maximum
  over every system the file holds) and the static engine functions (``templates/fuzzy_engine.c``), whose
  entry point is ``static int sf_eval(const sf_fis *f, const sf_real *in, sf_real *out)``;
- :func:`system_tables` — the ``static const`` tables of one system and its ``static const sf_fis IDENT``.

Only the public attributes of :class:`~stablefuzzy.fuzzy.system.FuzzySystem` are read (variables, terms and
their MATLAB parameters, rules, operators, policies, :attr:`~stablefuzzy.fuzzy.system.FuzzySystem.is_exact`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from stablefuzzy.errors import ExportError
from stablefuzzy.fuzzy.membership import MembershipFunction
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["DOUBLE", "PRECISIONS", "SINGLE", "Precision", "c_identifier", "check_exportable", "engine_source",
           "system_tables", "template"]

# Membership families in C (the ``SF_*`` enum of templates/fuzzy_engine.c) and their 4 parameters there.
_TRAP, _GAUSS, _GAUSS2, _GBELL, _SIG, _DSIG, _PSIG, _SMF, _ZMF, _PIMF = range(10)
_FAMILIES: dict[str, tuple[int, Callable[[tuple[float, ...]], tuple[float, ...]]]] = {
    "trimf": (_TRAP, lambda p: (p[0], p[1], p[1], p[2])),  # a triangle is the trapezoid (a, b, b, c)
    "trapmf": (_TRAP, lambda p: p),
    "gaussmf": (_GAUSS, lambda p: p),
    "gauss2mf": (_GAUSS2, lambda p: p),
    "gbellmf": (_GBELL, lambda p: p),
    "sigmf": (_SIG, lambda p: p),
    "dsigmf": (_DSIG, lambda p: p),
    "psigmf": (_PSIG, lambda p: p),
    "smf": (_SMF, lambda p: p),
    "zmf": (_ZMF, lambda p: p),
    "pimf": (_PIMF, lambda p: p),
}
_PL_OUTPUT = ("trimf", "trapmf")
_AGG = {"max": 0, "sum": 1, "probor": 2}
_AGG_SUM_PER_RULE = 3


def template(name: str) -> str:
    """Text of ``stablefuzzy/io/templates/NAME`` (package data)."""
    return files("stablefuzzy.io").joinpath("templates", name).read_text(encoding="utf-8")


@dataclass(frozen=True, slots=True)
class Precision:
    """A C floating type for the generated code.

    Attributes
    ----------
    name : {"double", "single"}
        The command-line name.
    ctype : str
        ``double`` or ``float``.
    suffix : str
        Literal suffix (``f`` for float).
    math_suffix : str
        Suffix of the <math.h> functions (``expf`` …).
    dtype : type
        The NumPy type of the C values (tables are rounded to it).
    """

    name: str
    ctype: str
    suffix: str
    math_suffix: str
    dtype: type

    def literal(self, value: float) -> str:
        """A C literal that reads back to ``value`` rounded to this type (``repr`` is the shortest round trip)."""
        text = repr(float(self.dtype(value)))
        return text + self.suffix

    def preamble(self) -> str:
        m = self.math_suffix
        paste = f" ## {self.suffix}" if self.suffix else ""
        return (f"typedef {self.ctype} sf_real;\n#define SF_C(x) (x{paste})\n#define SF_EXP exp{m}\n"
                f"#define SF_TANH tanh{m}\n#define SF_POW pow{m}\n#define SF_FABS fabs{m}\n")


DOUBLE = Precision("double", "double", "", "", np.float64)
SINGLE = Precision("single", "float", "f", "f", np.float32)
PRECISIONS = {p.name: p for p in (DOUBLE, SINGLE)}


def c_identifier(text: str) -> str:
    """A C identifier from a name or file stem: other characters become ``_``; never starts with a digit."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", text).strip("_") or "fis"
    return f"fis_{ident}" if ident[0].isdigit() else ident


def _family(mf: MembershipFunction, where: str) -> tuple[int, tuple[float, ...]]:
    try:
        kind, params = _FAMILIES[mf.matlab_name]
    except KeyError:
        raise ExportError(f"{where}: membership family {mf.matlab_name!r} has no C implementation") from None
    return kind, tuple(params(mf.params))


def check_exportable(system: FuzzySystem) -> None:
    """Raise :class:`~stablefuzzy.errors.ExportError` unless the C engine evaluates ``system`` exactly as Python.

    Qualifies: a Sugeno system (wtaver / wtsum), or a Mamdani system whose output terms are all piecewise
    linear with the centroid or area-weighted defuzzification that :attr:`FuzzySystem.is_exact` computes in
    closed form; inputs of any family of :mod:`stablefuzzy.fuzzy.membership`.
    """
    for var in system.inputs:
        for term in var.terms:
            _family(term.mf, f"system {system.name!r}: input {var.name!r} term {term.name!r}")
    if system.kind == "sugeno":
        return
    for var in system.outputs:
        for term in var.terms:
            if term.mf.matlab_name not in _PL_OUTPUT:
                raise ExportError(
                    f"system {system.name!r}: output {var.name!r} term {term.name!r} is {term.mf.matlab_name} "
                    "(curved): its centroid is a quadrature, not the exact closed form; only triangles and "
                    "trapezoids export")
    if not system.is_exact:
        raise ExportError(
            f"system {system.name!r}: defuzzification {system.defuzzification!r} with aggregation "
            f"{system.aggregation!r} is not computed in closed form (only centroid / area_weighted export)")


def _max_sets(system: FuzzySystem) -> int:
    """Largest number of implied sets one output can hold (the C scratch size SF_MAX_SETS)."""
    if system.kind == "sugeno":
        return 1
    merging = system.defuzzification != "area_weighted" and (
        system.aggregation == "max" or (system.aggregation == "sum" and system.implication == "prod"))
    sizes = [1]
    for o, var in enumerate(system.outputs):
        acting = sum(r.consequent[o] is not None for r in system.rules)
        sizes.append(min(acting, var.n_terms) if merging else acting)
    return max(sizes)


def engine_source(precision: Precision, systems: Sequence[FuzzySystem]) -> str:
    """The typedef, math macros, scratch sizes (over ``systems``) and the static engine functions."""
    sizes = {
        "SF_MAX_IN": max(s.n_inputs for s in systems),
        "SF_MAX_IN_TERMS": max(sum(v.n_terms for v in s.inputs) for s in systems),
        "SF_MAX_RULES": max(max(1, len(s.rules)) for s in systems),
        "SF_MAX_SETS": max(_max_sets(s) for s in systems),
    }
    macros = "".join(f"#define {k} {v}\n" for k, v in sizes.items())
    return precision.preamble() + macros + "\n" + template("fuzzy_engine.c")


def _array(ctype: str, name: str, values: Iterable[str], inner: int = 0) -> str:
    """``static const CTYPE NAME[n] = {...};`` (``inner`` > 0: rows of that length), wrapped; never empty."""
    items = list(values) or ["0"] * max(1, inner)
    if inner:
        rows = ["{" + ", ".join(items[k:k + inner]) + "}" for k in range(0, len(items), inner)]
        shape, items = f"[{len(rows)}][{inner}]", rows
    else:
        shape = f"[{len(items)}]"
    lines, line = [], "   "
    for item in items:
        if len(line) + len(item) + 2 > 116:
            lines.append(line)
            line = "   "
        line += f" {item},"
    lines.append(line)
    return f"static const {ctype} {name}{shape} = {{\n" + "\n".join(lines) + "\n};\n"


def _gauss_legendre(rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights on [0, 1], row k − 1 the k-node rule (zero padded): those of the engine's kernel."""
    gx, gw = np.zeros((rows, rows)), np.zeros((rows, rows))
    for k in range(1, rows + 1):
        xk, wk = np.polynomial.legendre.leggauss(k)
        gx[k - 1, :k] = 0.5 * (xk + 1.0)
        gw[k - 1, :k] = 0.5 * wk
    return gx, gw


def _no_fire(system: FuzzySystem) -> tuple[int, list[float]]:
    if isinstance(system.no_fire, str):
        if system.no_fire == "raise":
            return 1, [0.0] * system.n_outputs
        return 0, [0.5 * (v.range[0] + v.range[1]) for v in system.outputs]  # midpoint, as the engine
    return 0, [float(system.no_fire)] * system.n_outputs


def _rule_arrays(system: FuzzySystem) -> tuple[list[int], list[int], list[int], list[float], list[int]]:
    ant, neg, is_or, wt, con = [], [], [], [], []
    for rule in system.rules:
        ant += [-1 if a is None else a for a in rule.antecedent]
        neg += [int(n) for n in rule.negated]
        is_or.append(int(rule.connective == "or"))
        wt.append(rule.weight)
        con += [-1 if c is None else c for c in rule.consequent]
    return ant, neg, is_or, wt, con


def _rule_grid(system: FuzzySystem) -> tuple[list[int], list[int]]:
    """(grid, strides) when the rules form a complete AND grid — one rule per combination of input terms, no OR,
    NOT or don't care (the paper's Table 1) — so that only combinations of non-zero terms are visited; else
    ([], strides). The rule base itself decides, as the engine's fast path does."""
    sizes = [v.n_terms for v in system.inputs]
    strides = [int(np.prod(sizes[i + 1:])) for i in range(len(sizes))]
    rules = system.rules
    if not rules or int(np.prod(sizes)) > 1 << 20 or any(
            r.connective == "or" or any(r.negated) or None in r.antecedent for r in rules):
        return [], strides
    flat = [sum(int(a) * s for a, s in zip(r.antecedent, strides, strict=True) if a is not None) for r in rules]
    if len(set(flat)) != len(flat):
        return [], strides
    grid = [-1] * int(np.prod(sizes))
    for k, cell in enumerate(flat):
        grid[cell] = k
    return grid, strides


def _output_parameters(system: FuzzySystem) -> list[float]:
    """Mamdani: the trapezoid (a, b, c, d) of every output term; Sugeno: (p₁ … p_n, r) of every term."""
    out: list[float] = []
    for var in system.outputs:
        for term in var.terms:
            p = term.mf.params
            if system.kind == "mamdani":
                out += _FAMILIES[term.mf.matlab_name][1](p)
            elif term.mf.matlab_name == "constant":
                out += [0.0] * system.n_inputs + [p[0]]
            else:  # linear: MATLAB order, coefficients then the constant
                if len(p) != system.n_inputs + 1:
                    raise ExportError(f"system {system.name!r}: output {var.name!r} term {term.name!r} has "
                                      f"{len(p) - 1} coefficients for {system.n_inputs} inputs")
                out += list(p)
    return out


def system_tables(system: FuzzySystem, ident: str, precision: Precision) -> str:
    """The ``static const`` tables of ``system`` and ``static const sf_fis IDENT`` pointing at them."""
    check_exportable(system)
    lit, real = precision.literal, "sf_real"
    kinds, params, first = [], [], [0]
    for var in system.inputs:
        for term in var.terms:
            kind, p = _family(term.mf, var.name)
            kinds.append(kind)
            params += list(p) + [0.0] * (4 - len(p))
        first.append(len(kinds))
    out_first = [0]
    for var in system.outputs:
        out_first.append(out_first[-1] + var.n_terms)
    ant, neg, is_or, wt, con = _rule_arrays(system)
    grid, strides = _rule_grid(system)
    raise_, fill = _no_fire(system)
    rows = (_max_sets(system) + 3) // 2 if system.kind == "mamdani" and system.aggregation == "probor" else 1
    gx, gw = _gauss_legendre(rows)
    agg = _AGG_SUM_PER_RULE if system.defuzzification == "area_weighted" else _AGG[system.aggregation]
    t = f"{ident}_"
    code = [
        f"/* ---- tables of fuzzy system '{system.name}' ---- */\n",
        _array("int", t + "in_first", map(str, first)),
        _array("unsigned char", t + "in_kind", map(str, kinds)),
        _array(real, t + "in_par", map(lit, params), 4),
        _array(real, t + "in_rng", (lit(x) for v in system.inputs for x in v.range), 2),
        _array("int", t + "ant", map(str, ant)),
        _array("unsigned char", t + "neg", map(str, neg)),
        _array("unsigned char", t + "is_or", map(str, is_or)),
        _array(real, t + "wt", map(lit, wt)),
        _array("int", t + "con", map(str, con)),
        _array("int", t + "out_first", map(str, out_first)),
        _array(real, t + "out_par", map(lit, _output_parameters(system))),
        _array(real, t + "out_rng", (lit(x) for v in system.outputs for x in v.range), 2),
        _array(real, t + "no_fire_value", map(lit, fill)),
        _array(real, t + "gl_x", map(lit, gx.ravel())),
        _array(real, t + "gl_w", map(lit, gw.ravel())),
        _array("int", t + "grid", map(str, grid)),
        _array("int", t + "strides", map(str, strides)),
    ]
    fields = {
        "n_in": system.n_inputs, "n_out": system.n_outputs, "n_rules": len(system.rules),
        "in_first": t + "in_first", "in_kind": t + "in_kind", "in_par": t + "in_par", "in_rng": t + "in_rng",
        "ant": t + "ant", "neg": t + "neg", "is_or": t + "is_or", "wt": t + "wt", "con": t + "con",
        "out_first": t + "out_first", "out_par": t + "out_par", "out_rng": t + "out_rng",
        "sugeno": int(system.kind == "sugeno"), "wtsum": int(system.defuzzification == "wtsum"),
        "and_prod": int(system.and_method == "prod"), "or_probor": int(system.or_method == "probor"),
        "imp_prod": int(system.implication == "prod"), "agg": agg, "no_fire_raise": raise_,
        "no_fire_value": t + "no_fire_value", "gl_x": t + "gl_x", "gl_w": t + "gl_w", "n_gl": rows,
        "n_grid": len(grid), "grid": t + "grid", "strides": t + "strides",
    }
    body = ",\n".join(f"    .{k} = {v}" for k, v in fields.items())
    code.append(f"static const sf_fis {ident} = {{\n{body}\n}};\n")
    return "".join(code)
