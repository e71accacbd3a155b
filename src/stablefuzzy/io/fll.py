"""fuzzylite's FuzzyLite Language (FLL): :func:`save_fll`.

The file has an ``Engine:`` line, one ``InputVariable:`` / ``OutputVariable:`` block per variable and one
``RuleBlock:``, each property indented by two spaces::

    Engine: fpd
    InputVariable: e
      enabled: true
      range: -1.0 1.0
      lock-range: true
      term: NS Triangle -0.5 -0.25 0.0
    OutputVariable: u
      …
      aggregation: Maximum
      defuzzifier: Centroid 1000
      default: nan
      lock-previous: false
    RuleBlock: mamdani
      enabled: true
      conjunction: Minimum
      disjunction: Maximum
      implication: Minimum
      activation: General
      rule: if e is NS and edot is Z then u is PS with 1.0

Terms and fuzzylite's parameter order (MATLAB's in brackets):

=====================  ==============================  ==============================
MATLAB                 fuzzylite                       fuzzylite parameters
=====================  ==============================  ==============================
trimf [a b c]          Triangle                        a b c
trapmf [a b c d]       Trapezoid                       a b c d
gaussmf [σ c]          Gaussian                        c σ (mean, standard deviation)
gauss2mf [σ1 c1 σ2 c2] GaussianProduct                 c1 σ1 c2 σ2
gbellmf [a b c]        Bell                            c a b (centre, width, slope)
sigmf [a c]            Sigmoid                         c a (inflection, slope)
dsigmf [a1 c1 a2 c2]   SigmoidDifference               c1 a1 a2 c2 (left, rising, falling, right)
psigmf [a1 c1 a2 c2]   SigmoidProduct                  c1 a1 a2 c2
pimf [a b c d]         PiShape                         a b c d
smf [a b] / zmf [a b]  SShape / ZShape                 a b (start, end)
constant [z]           Constant                        z
linear [p1 … pn r]     Linear                          p1 … pn r
=====================  ==============================  ==============================

Operators: min → ``Minimum``, prod → ``AlgebraicProduct``, max → ``Maximum``, probor → ``AlgebraicSum``, and
aggregation sum (the plain sum) → ``UnboundedSum``. The paper's ``area_weighted`` defuzzification (eq. (11)) is the
centroid of the sum of the implied sets: ``UnboundedSum`` aggregation with ``Centroid``. Inputs get
``lock-range: true`` because our inputs are clipped to their range; outputs ``lock-range: false``. The
nothing-fired policy becomes ``default:`` (``nan`` for ``"raise"``, the range midpoint, or the given number).

Differences fuzzylite cannot express: its integral defuzzifiers sample the output range (``resolution``
points) where ours is exact; its ``SmallestOfMaximum`` / ``LargestOfMaximum`` are the smallest / largest *value*,
MATLAB's (and ours) the smallest / largest in *magnitude* (they agree on ranges that do not straddle zero).

Names must be FLL identifiers: every character other than a letter, digit, ``_`` or ``.`` becomes ``_``, and a
name equal to a rule keyword or hedge (if, is, then, and, or, with, not, any, extremely, seldom, somewhat, very)
gets a trailing ``_``. FLL rules refer to terms and variables by name, so names that repeat (MATLAB allows it:
its rules refer by index) or that map to the same identifier are made unique, deterministically: the first keeps
its name, the k-th becomes ``name_k`` (``out1mf``, ``out1mf_2``, …; a label already taken is skipped), with one
:class:`~stablefuzzy.errors.DuplicateNameWarning` line listing the renamings.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Callable, Iterable

from stablefuzzy._atomic import atomic_write
from stablefuzzy.errors import DuplicateNameWarning, ParameterError
from stablefuzzy.fuzzy.partitions import LinguisticVariable, unique_names
from stablefuzzy.fuzzy.rules import Rule
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["save_fll"]

_Params = tuple[float, ...]


def _same(p: _Params) -> _Params:
    return p


#: MATLAB MF name → (fuzzylite term class, parameter reordering).
_TERMS: dict[str, tuple[str, Callable[[_Params], _Params]]] = {
    "trimf": ("Triangle", _same),
    "trapmf": ("Trapezoid", _same),
    "gaussmf": ("Gaussian", lambda p: (p[1], p[0])),
    "gauss2mf": ("GaussianProduct", lambda p: (p[1], p[0], p[3], p[2])),
    "gbellmf": ("Bell", lambda p: (p[2], p[0], p[1])),
    "sigmf": ("Sigmoid", lambda p: (p[1], p[0])),
    "dsigmf": ("SigmoidDifference", lambda p: (p[1], p[0], p[2], p[3])),
    "psigmf": ("SigmoidProduct", lambda p: (p[1], p[0], p[2], p[3])),
    "pimf": ("PiShape", _same),
    "smf": ("SShape", _same),
    "zmf": ("ZShape", _same),
    "constant": ("Constant", _same),
    "linear": ("Linear", _same),
}
_NORMS = {
    "min": "Minimum",
    "prod": "AlgebraicProduct",
    "max": "Maximum",
    "probor": "AlgebraicSum",
    "sum": "UnboundedSum",
}
_DEFUZZIFIERS = {
    "centroid": "Centroid",
    "area_weighted": "Centroid",
    "bisector": "Bisector",
    "mom": "MeanOfMaximum",
    "som": "SmallestOfMaximum",
    "lom": "LargestOfMaximum",
    "wtaver": "WeightedAverage TakagiSugeno",
    "wtsum": "WeightedSum TakagiSugeno",
}
_KEYWORDS = frozenset(
    ("if", "is", "then", "and", "or", "with", "not", "any", "extremely", "seldom", "somewhat", "very")
)
_INVALID = re.compile(r"[^A-Za-z0-9_.]")


def _identifier(name: str) -> str:
    ident = _INVALID.sub("_", name) or "_"
    return ident + "_" if ident.lower() in _KEYWORDS else ident


def _identifiers(names: Iterable[str]) -> list[str]:
    """FLL identifiers of ``names``, made unique (:func:`~stablefuzzy.fuzzy.partitions.unique_names`)."""
    return list(unique_names(_identifier(n) for n in names))


def _num(x: float) -> str:
    return repr(float(x))


def _variable_lines(
    header: str, var: LinguisticVariable, ident: str, term_idents: list[str], extra: list[str]
) -> list[str]:
    lo, hi = var.range
    lines = [f"{header}: {ident}", "  enabled: true", f"  range: {_num(lo)} {_num(hi)}", *extra]
    for term, term_ident in zip(var.terms, term_idents, strict=True):
        cls, order = _TERMS[term.mf.matlab_name]
        lines.append(f"  term: {term_ident} {cls} {' '.join(_num(p) for p in order(term.mf.params))}")
    return lines


def _rule_text(rule: Rule, in_idents: list[str], out_idents: list[str], terms: list[list[str]], n_in: int) -> str:
    clauses = [
        f"{in_idents[i]} is {'not ' if rule.negated[i] else ''}{terms[i][a]}"
        for i, a in enumerate(rule.antecedent)
        if a is not None
    ]
    outputs = [f"{out_idents[o]} is {terms[n_in + o][c]}" for o, c in enumerate(rule.consequent) if c is not None]
    return f"if {f' {rule.connective} '.join(clauses)} then {' and '.join(outputs)} with {_num(rule.weight)}"


def _fll_text(system: FuzzySystem, resolution: int) -> str:
    variables = system.inputs + system.outputs
    idents = _identifiers(v.name for v in variables)
    terms = [_identifiers(v.term_names) for v in variables]
    renamed = [f"{old!r} → {new}" for var, new_terms in zip(variables, terms, strict=True)
               for old, new in zip(var.term_names, new_terms, strict=True) if _identifier(old) != new]
    renamed += [f"{v.name!r} → {new}" for v, new in zip(variables, idents, strict=True) if _identifier(v.name) != new]
    if renamed:
        shown = ", ".join(renamed[:3]) + (f", … ({len(renamed)} in all)" if len(renamed) > 3 else "")
        warnings.warn(f"save_fll: repeated names made unique (FLL refers by name), the k-th getting _k: {shown}",
                      DuplicateNameWarning, stacklevel=3)
    n_in = system.n_inputs
    if system.no_fire == "raise":
        defaults = ["nan"] * system.n_outputs
    elif system.no_fire == "midpoint":
        defaults = [_num(0.5 * (v.range[0] + v.range[1])) for v in system.outputs]
    else:
        defaults = [_num(float(system.no_fire))] * system.n_outputs
    mamdani = system.kind == "mamdani"
    if not mamdani:
        aggregation = "none"
        defuzzifier = _DEFUZZIFIERS[system.defuzzification]
    else:
        aggregation = _NORMS["sum" if system.defuzzification == "area_weighted" else system.aggregation]
        defuzzifier = f"{_DEFUZZIFIERS[system.defuzzification]} {resolution}"
    lines = [f"Engine: {_identifier(system.name)}"]
    for k, var in enumerate(system.inputs):
        lines += _variable_lines("InputVariable", var, idents[k], terms[k], ["  lock-range: true"])
    for k, var in enumerate(system.outputs):
        extra = [
            "  lock-range: false",
            f"  aggregation: {aggregation}",
            f"  defuzzifier: {defuzzifier}",
            f"  default: {defaults[k]}",
            "  lock-previous: false",
        ]
        lines += _variable_lines("OutputVariable", var, idents[n_in + k], terms[n_in + k], extra)
    lines += [
        f"RuleBlock: {system.kind}",
        "  enabled: true",
        f"  conjunction: {_NORMS[system.and_method]}",
        f"  disjunction: {_NORMS[system.or_method]}",
        f"  implication: {_NORMS[system.implication] if mamdani else 'none'}",
        "  activation: General",
    ]
    lines += [f"  rule: {_rule_text(r, idents[:n_in], idents[n_in:], terms, n_in)}" for r in system.rules]
    return "\n".join(lines) + "\n"


def save_fll(system: FuzzySystem, path: str | os.PathLike[str], *, resolution: int = 1000) -> None:
    """Write ``system`` in fuzzylite's FLL format, atomically (temporary file, then rename).

    Parameters
    ----------
    system : FuzzySystem
        Mamdani or Sugeno system.
    path : path-like
        The ``.fll`` file.
    resolution : int
        Number of samples fuzzylite's Mamdani defuzzifiers use over the output range (ours are exact; see the
        module docstring for the differences fuzzylite cannot express).

    Raises
    ------
    ParameterError
        ``resolution`` is not an integer ≥ 2.

    Warns
    -----
    DuplicateNameWarning
        Names repeat or map to the same identifier: they are made unique as the module docstring states.
    """
    if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 2:
        raise ParameterError(f"save_fll: resolution must be an integer ≥ 2, got {resolution!r}")
    text = _fll_text(system, resolution)
    with atomic_write(path) as fh:
        fh.write(text)
