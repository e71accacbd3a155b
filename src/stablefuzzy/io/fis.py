"""MATLAB Fuzzy Logic Toolbox ``.fis`` files: :func:`load_fis` and :func:`save_fis`.

A ``.fis`` file is a text file of sections::

    [System]                       Name, Type, NumInputs, NumOutputs, NumRules and the five operators
    [Input1] … [InputN]            Name, Range=[lo hi], NumMFs, MF1='name':'trimf',[a b c] …
    [Output1] … [OutputM]          the same (Sugeno outputs: 'constant' / 'linear')
    [Rules]                        one rule a line: ``1 -2 0, 3 (1) : 1``

A rule line holds, per input, the 1-based MF index (negative = NOT, 0 = don't care), a comma, per output the MF
index (0 = the rule leaves that output alone), the weight in parentheses and the connective (``: 1`` AND,
``: 2`` OR). The comma may stand with or without spaces around it, or be absent (older MATLAB versions): the
first NumInputs indices are then the antecedent. Negated consequents (a negative output index) are not supported
and raise :class:`~stablefuzzy.errors.FisFormatError`, as do fuzzylite's hedges (fractional indices).

Operators and defuzzification map one to one onto :class:`~stablefuzzy.fuzzy.system.FuzzySystem` fields (MATLAB's
names are ours; case is ignored on reading):

============  ======================================  =====================================================
key           MATLAB names                            FuzzySystem field
============  ======================================  =====================================================
Type          mamdani, sugeno                         ``kind``
AndMethod     min, prod                               ``and_method``
OrMethod      max, probor                             ``or_method``
ImpMethod     min, prod                               ``implication``
AggMethod     max, sum, probor                        ``aggregation`` (``sum``: the plain sum, as MATLAB)
DefuzzMethod  centroid, bisector, mom, som, lom        ``defuzzification`` (Mamdani)
DefuzzMethod  wtaver, wtsum                           ``defuzzification`` (Sugeno)
============  ======================================  =====================================================

``DefuzzMethod='area_weighted'`` (the paper's eq. (11)) is a stablefuzzy extension; MATLAB would look for a
function of that name. ``OrMethod='sum'`` (written by some tools, e.g. fuzzylite's exports of MATLAB's examples)
has no defined meaning for OR and is accepted only when no rule uses OR, where it has no effect (it is then read
as ``max``); otherwise it raises :class:`~stablefuzzy.errors.FisFormatError`.

Extra keys written by other tools (fuzzylite's exporter, ``Version=4.0``) are accepted and ignored: ``Version``
in [System]; in variable sections ``Enabled`` (must be 1: disabled variables are not supported), ``Default``
(fuzzylite's per-output value when nothing fires, often ``nan``: the policy is the ``no_fire`` argument of
:func:`load_fis` instead), ``LockValid``, ``LockRange``, ``LockPrevious`` and ``Lock`` (fuzzylite's output
locking; our inputs are always clipped to their range, outputs never are). fuzzylite writes operators it has
not set as empty strings: ``ImpMethod=''`` / ``AggMethod=''`` are accepted for Sugeno systems (which do not use
them), ``AndMethod=''`` / ``OrMethod=''`` when no rule needs that connective.

Files of old MATLAB versions: every MF's parameter list padded with zeros to the longest one (``gbellmf`` with
4 parameters in the slbb demo, ``zmf`` with 4 in sltbu) is read as MATLAB reads it, the padding dropped (only
trailing zeros; anything else is an error); an input with ``NumMFs=0`` (sltbu: inputs only the linear outputs
use) is accepted in a Sugeno system, its rule indices must be 0.

Ranges: lo ≤ hi; an empty range (lo = hi, e.g. ``Range=[0 0]`` in MATLAB's juggler demo) is accepted for Sugeno
outputs, whose range is never used. Every number must be finite with magnitude ≤ 1e150
(:data:`~stablefuzzy.fuzzy.partitions.MAX_MAGNITUDE`): beyond it the centroid's moments would overflow to inf,
so such a file is refused with its line named.
Blank lines and lines starting with ``%`` or ``#`` are skipped. Any other key is an error, so that a misspelt
key is reported rather than silently ignored.

The nothing-fired policy and the quadrature tolerance are evaluation settings the format does not hold: they are
arguments of :func:`load_fis`. Everything else round-trips exactly: :func:`save_fis` writes every float with
``repr`` (shortest string that reads back to the same double), so ``load_fis(save_fis(s))`` equals ``s`` when
loaded with the same ``no_fire`` and ``quad_tol``.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from stablefuzzy._atomic import atomic_write
from stablefuzzy.errors import DuplicateNameWarning, FisFormatError, ParameterError
from stablefuzzy.fuzzy.membership import MEMBERSHIP_TYPES, MembershipFunction, membership_from_matlab
from stablefuzzy.fuzzy.partitions import MAX_MAGNITUDE, LinguisticVariable, Term, unique_names
from stablefuzzy.fuzzy.rules import Rule
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["load_fis", "save_fis"]

_SYSTEM_KEYS = (
    "Name",
    "Type",
    "NumInputs",
    "NumOutputs",
    "NumRules",
    "AndMethod",
    "OrMethod",
    "ImpMethod",
    "AggMethod",
    "DefuzzMethod",
)
_SYSTEM_IGNORED = ("Version",)
_VARIABLE_KEYS = ("Name", "Range", "NumMFs")
_VARIABLE_IGNORED = ("Enabled", "Default", "LockValid", "LockRange", "LockPrevious", "Lock")
#: Operator keys a Sugeno system does not use; fuzzylite writes them empty (``ImpMethod=''``).
_SUGENO_UNUSED = ("ImpMethod", "AggMethod")
#: OrMethod values accepted only when no rule uses OR (read as max): fuzzylite's AlgebraicSum ('sum') and unset.
_OR_UNUSED = ("sum", "")

_CHOICES = {
    "Type": ("mamdani", "sugeno"),
    "AndMethod": ("min", "prod"),
    "OrMethod": ("max", "probor"),
    "ImpMethod": ("min", "prod"),
    "AggMethod": ("max", "sum", "probor"),
}
_DEFUZZ = {
    "mamdani": ("centroid", "bisector", "mom", "som", "lom", "area_weighted"),
    "sugeno": ("wtaver", "wtsum"),
}
_SUGENO_MF = ("constant", "linear")

_SECTION_RE = re.compile(r"\[(System|Rules|(Input|Output)([1-9][0-9]*))\]")
_MF_KEY_RE = re.compile(r"MF([1-9][0-9]*)")
_MF_VALUE_RE = re.compile(r"'(?P<name>[^']*)'\s*:\s*'(?P<kind>[^']*)'\s*,\s*\[(?P<params>[^\]]*)\]")
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE_RE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_SEPARATORS_RE = re.compile(r"[\s,]+")


@dataclass
class _Section:
    """One ``[Name]`` block: its header line, its ``key=value`` entries (with line numbers) or its rule lines."""

    name: str
    line: int
    entries: dict[str, tuple[int, str]] = field(default_factory=dict)
    lines: list[tuple[int, str]] = field(default_factory=list)


class _Reader:
    """Parser state: the file name for messages, and helpers that raise :class:`FisFormatError`."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = str(path)

    def error(self, line: int | None, problem: str) -> FisFormatError:
        return FisFormatError(self.path, line, problem)

    # ---------------------------------------------------------------- lexical level
    def sections(self, text: str) -> dict[str, _Section]:
        sections: dict[str, _Section] = {}
        current: _Section | None = None
        for no, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or line.startswith(("%", "#")):
                continue
            if line.startswith("["):
                m = _SECTION_RE.fullmatch(line)
                if m is None:
                    raise self.error(
                        no, f"unknown section header {line!r} (expected [System], [InputN], [OutputN] or [Rules])"
                    )
                name = m.group(1)
                if name in sections:
                    raise self.error(no, f"duplicate section [{name}] (first at line {sections[name].line})")
                current = sections[name] = _Section(name, no)
                continue
            if current is None:
                raise self.error(no, f"text before the first section: {line!r}")
            if current.name == "Rules":
                current.lines.append((no, line))
                continue
            key, sep, value = line.partition("=")
            key = key.strip()
            if not sep or not key:
                raise self.error(no, f"expected key=value in [{current.name}], got {line!r}")
            if key in current.entries:
                raise self.error(
                    no, f"duplicate key {key!r} in [{current.name}] (first at line {current.entries[key][0]})"
                )
            current.entries[key] = (no, value.strip())
        return sections

    def require(self, section: _Section, key: str) -> tuple[int, str]:
        try:
            return section.entries[key]
        except KeyError:
            raise self.error(section.line, f"[{section.name}] has no {key}= line") from None

    def check_keys(self, section: _Section, known: tuple[str, ...], ignored: tuple[str, ...], mf: bool) -> None:
        for key, (no, value) in section.entries.items():
            if key in known or (mf and _MF_KEY_RE.fullmatch(key)):
                continue
            if key not in ignored:
                raise self.error(
                    no,
                    f"unknown key {key!r} in [{section.name}] (known: {', '.join(known + ignored)}"
                    + (", MF1, MF2, …)" if mf else ")"),
                )
            if key == "Enabled" and self.number(no, value, "Enabled") != 1.0:
                raise self.error(no, f"Enabled={value} in [{section.name}]: disabled variables are not supported")

    # ---------------------------------------------------------------- values
    def string(self, no: int, value: str, key: str) -> str:
        if len(value) >= 2 and value[0] == value[-1] == "'":
            value = value[1:-1]
        if "'" in value:
            raise self.error(no, f"{key}: malformed quoted string {value!r}")
        return value

    def number(self, no: int, token: str, what: str) -> float:
        token = token.strip()
        if _NUMBER_RE.fullmatch(token) and math.isfinite(value := float(token)):
            if abs(value) > MAX_MAGNITUDE:  # finite, but the centroid's moments (≈ value²) would overflow
                raise self.error(
                    no, f"{what}: {token!r} overflows (magnitudes up to {MAX_MAGNITUDE:g} keep every moment finite)"
                )
            return value
        if _NUMBER_RE.fullmatch(token) or _NON_FINITE_RE.fullmatch(token):  # overflow (1e400), nan, inf
            raise self.error(no, f"{what}: {token!r} is not a finite number")
        raise self.error(no, f"{what}: {token!r} is not a number")

    def count(self, section: _Section, key: str, minimum: int) -> tuple[int, int]:
        no, value = self.require(section, key)
        x = self.number(no, value, key)
        if not x.is_integer() or x < minimum:
            raise self.error(no, f"{key}={value} must be an integer ≥ {minimum}")
        return no, int(x)

    def numbers(self, no: int, text: str, what: str) -> list[float]:
        text = text.strip()
        if not text:
            return []
        return [self.number(no, tok, what) for tok in _SEPARATORS_RE.split(text) if tok]

    def operator_text(self, section: _Section, key: str) -> str:
        """The value of an operator key, '' when absent or empty (as fuzzylite writes unused operators)."""
        if key not in section.entries:
            return ""
        return self.string(*section.entries[key], key).strip()

    def choice(self, section: _Section, key: str, allowed: tuple[str, ...]) -> tuple[int, str]:
        no, value = self.require(section, key)
        name = self.string(no, value, key).strip().lower()
        if name not in allowed:
            raise self.error(no, f"{key}={value} is not supported (supported: {', '.join(allowed)})")
        return no, name

    # ---------------------------------------------------------------- variables
    def variable(self, section: _Section, role: str, kind: str, n_inputs: int) -> LinguisticVariable:
        self.check_keys(section, _VARIABLE_KEYS, _VARIABLE_IGNORED, mf=True)
        name_no, name_value = self.require(section, "Name")
        name = self.string(name_no, name_value, "Name")
        range_no, range_value = self.require(section, "Range")
        m = re.fullmatch(r"\[(.*)\]", range_value)
        if m is None:
            raise self.error(range_no, f"Range must be [lo hi], got {range_value!r}")
        bounds = self.numbers(range_no, m.group(1), "Range")
        if len(bounds) != 2 or not bounds[0] <= bounds[1]:
            raise self.error(range_no, f"Range must be two numbers lo ≤ hi, got {range_value!r}")
        if bounds[0] == bounds[1] and not (role == "output" and kind == "sugeno"):
            raise self.error(
                range_no, f"Range={range_value} is empty: only a Sugeno output (whose range is unused) may have lo = hi"
            )
        count_no, n_mfs = self.count(section, "NumMFs", 0)  # 0: an input only linear outputs use (sltbu)
        if n_mfs == 0 and not (role == "input" and kind == "sugeno"):
            raise self.error(count_no, f"NumMFs=0 in [{section.name}]: only a Sugeno input may have no MFs")
        mf_lines: dict[int, tuple[int, str]] = {}
        for key, (no, value) in section.entries.items():
            km = _MF_KEY_RE.fullmatch(key)
            if km is None:
                continue
            k = int(km.group(1))
            if k > n_mfs:
                raise self.error(no, f"{key} but NumMFs={n_mfs} in [{section.name}]")
            mf_lines[k] = (no, value)
        missing = [k for k in range(1, n_mfs + 1) if k not in mf_lines]
        if missing:
            raise self.error(count_no, f"NumMFs={n_mfs} but [{section.name}] has no MF{missing[0]}= line")
        terms = tuple(self.term(*mf_lines[k], f"MF{k}", role, kind, n_inputs) for k in range(1, n_mfs + 1))
        try:
            return LinguisticVariable(name, (bounds[0], bounds[1]), terms)
        except ParameterError as exc:
            raise self.error(name_no, str(exc)) from None

    def term(self, no: int, value: str, key: str, role: str, kind: str, n_inputs: int) -> Term:
        m = _MF_VALUE_RE.fullmatch(value)
        if m is None:
            raise self.error(no, f"{key}: expected 'name':'type',[parameters], got {value!r}")
        mf_kind = m.group("kind").strip().lower()
        if mf_kind not in MEMBERSHIP_TYPES:
            raise self.error(
                no,
                f"{key}: unknown membership function type {m.group('kind')!r} (known: {', '.join(MEMBERSHIP_TYPES)})",
            )
        sugeno_mf = mf_kind in _SUGENO_MF
        if role == "input" and sugeno_mf:
            raise self.error(no, f"{key}: {mf_kind!r} is a Sugeno output function, not an input membership function")
        if role == "output" and sugeno_mf != (kind == "sugeno"):
            raise self.error(no, f"{key}: a {kind} output cannot have a {mf_kind!r} term")
        params = self.numbers(no, m.group("params"), f"{key} parameters")
        count = MEMBERSHIP_TYPES[mf_kind].n_params
        if count is not None and len(params) > count and not any(params[count:]):
            params = params[:count]  # old MATLAB versions pad every MF's parameters with zeros (slbb: gbellmf, 4)
        if mf_kind == "linear" and len(params) != n_inputs + 1:
            raise self.error(
                no, f"{key}: 'linear' needs {n_inputs + 1} parameters (one per input and a constant), got {len(params)}"
            )
        try:
            mf: MembershipFunction = membership_from_matlab(mf_kind, params)
            return Term(m.group("name"), mf)
        except ParameterError as exc:
            raise self.error(no, f"{key}: {exc}") from None

    # ---------------------------------------------------------------- rules
    def rule(
        self, no: int, line: str, inputs: tuple[LinguisticVariable, ...], outputs: tuple[LinguisticVariable, ...]
    ) -> Rule:
        shape = "expected a rule like '1 -2 0, 3 (1) : 1'"
        body, sep, connective = line.rpartition(":")
        connective = connective.strip()
        if not sep or connective not in ("1", "2"):
            raise self.error(no, f"{shape}: the connective after ':' must be 1 (AND) or 2 (OR), got {line!r}")
        m = re.fullmatch(r"([^()]*)\(([^()]*)\)\s*", body)
        if m is None:
            raise self.error(no, f"{shape}: the weight in parentheses is missing, got {line!r}")
        indices, weight_text = m.groups()
        weight = self.number(no, weight_text, "rule weight")
        if not 0.0 <= weight <= 1.0:
            raise self.error(no, f"rule weight {weight_text.strip()} is outside [0, 1]")
        if indices.count(",") > 1:
            raise self.error(no, f"{shape}: more than one comma in {line!r}")
        if "," in indices:
            left, _, right = indices.partition(",")
            ant_tokens, con_tokens = left.split(), right.split()
        else:
            tokens = indices.split()
            ant_tokens, con_tokens = tokens[: len(inputs)], tokens[len(inputs) :]
        if len(ant_tokens) != len(inputs) or len(con_tokens) != len(outputs):
            raise self.error(
                no,
                f"{len(ant_tokens)} input and {len(con_tokens)} output indices, but the system has "
                f"NumInputs={len(inputs)} and NumOutputs={len(outputs)}: {line!r}",
            )
        antecedent: list[int | None] = []
        negated: list[bool] = []
        for k, (tok, var) in enumerate(zip(ant_tokens, inputs, strict=True), start=1):
            code = self.index(no, tok, f"input {k} {var.name!r}", var)
            antecedent.append(None if code == 0 else abs(code) - 1)
            negated.append(code < 0)
        consequent: list[int | None] = []
        for k, (tok, var) in enumerate(zip(con_tokens, outputs, strict=True), start=1):
            code = self.index(no, tok, f"output {k} {var.name!r}", var)
            if code < 0:
                raise self.error(no, f"negated consequent {tok} for output {k} {var.name!r} is not supported")
            consequent.append(None if code == 0 else code - 1)
        if all(a is None for a in antecedent):
            raise self.error(no, "every input index is 0 (don't care): the rule has no antecedent")
        if all(c is None for c in consequent):
            raise self.error(no, "every output index is 0: the rule acts on no output")
        return Rule(tuple(antecedent), tuple(consequent), tuple(negated), "and" if connective == "1" else "or", weight)

    def index(self, no: int, token: str, what: str, var: LinguisticVariable) -> int:
        x = self.number(no, token, f"rule index of {what}")
        if not x.is_integer():
            raise self.error(no, f"rule index {token} of {what} is not an integer (hedges are not supported)")
        if abs(x) > var.n_terms:
            raise self.error(no, f"rule names MF {int(abs(x))} of {what}, which has {var.n_terms} MFs")
        return int(x)

    # ---------------------------------------------------------------- the whole file
    def system(self, text: str, no_fire: str | float, quad_tol: float) -> FuzzySystem:
        sections = self.sections(text)
        end = max(1, len(text.splitlines()))  # a missing section is reported at the end of the file
        if "System" not in sections:
            raise self.error(end, "missing section [System] (end of file reached)")
        sys_ = sections["System"]
        self.check_keys(sys_, _SYSTEM_KEYS, _SYSTEM_IGNORED, mf=False)
        name = self.string(*sys_.entries["Name"], "Name") if "Name" in sys_.entries else Path(self.path).stem
        _, kind = self.choice(sys_, "Type", _CHOICES["Type"])
        n_in_no, n_in = self.count(sys_, "NumInputs", 1)
        n_out_no, n_out = self.count(sys_, "NumOutputs", 1)
        n_rules_no, n_rules = self.count(sys_, "NumRules", 0)
        and_method = "min"  # fuzzylite writes AndMethod='' when no conjunction is set: accepted if none is needed
        if self.operator_text(sys_, "AndMethod") or "AndMethod" not in sys_.entries:
            _, and_method = self.choice(sys_, "AndMethod", _CHOICES["AndMethod"])
        or_no, or_value = self.require(sys_, "OrMethod")
        or_method = self.string(or_no, or_value, "OrMethod").strip().lower()
        if or_method not in _OR_UNUSED:
            _, or_method = self.choice(sys_, "OrMethod", _CHOICES["OrMethod"])
        implication, aggregation = "min", "max"  # unused by Sugeno systems, where fuzzylite writes them empty
        if kind == "mamdani" or self.operator_text(sys_, "ImpMethod"):
            _, implication = self.choice(sys_, "ImpMethod", _CHOICES["ImpMethod"])
        if kind == "mamdani" or self.operator_text(sys_, "AggMethod"):
            _, aggregation = self.choice(sys_, "AggMethod", _CHOICES["AggMethod"])
        _, defuzzification = self.choice(sys_, "DefuzzMethod", _DEFUZZ[kind])
        for role, n, count_no in (("Input", n_in, n_in_no), ("Output", n_out, n_out_no)):
            for sec in sections.values():
                m = _SECTION_RE.fullmatch(f"[{sec.name}]")
                if m is not None and m.group(2) == role and int(m.group(3)) > n:
                    raise self.error(sec.line, f"section [{sec.name}] but Num{role}s={n}")
            for k in range(1, n + 1):
                if f"{role}{k}" not in sections:
                    raise self.error(count_no, f"Num{role}s={n} but there is no section [{role}{k}]")
        if "Rules" not in sections:
            raise self.error(end, "missing section [Rules] (end of file reached)")
        inputs = tuple(self.variable(sections[f"Input{k}"], "input", kind, n_in) for k in range(1, n_in + 1))
        outputs = tuple(self.variable(sections[f"Output{k}"], "output", kind, n_in) for k in range(1, n_out + 1))
        rule_lines = sections["Rules"].lines
        if len(rule_lines) != n_rules:
            raise self.error(n_rules_no, f"NumRules={n_rules} but [Rules] has {len(rule_lines)} rule lines")
        rules = tuple(self.rule(no, line, inputs, outputs) for no, line in rule_lines)
        warn_duplicate_names(self.path, inputs, outputs)
        if or_method in _OR_UNUSED:
            used = [no for (no, _), r in zip(rule_lines, rules, strict=True) if r.connective == "or"]
            if used:
                raise self.error(
                    used[0], f"OR rule with OrMethod='{or_method}', which defines no OR (supported: max, probor)"
                )
            or_method = "max"  # no rule uses OR: the setting has no effect
        if not self.operator_text(sys_, "AndMethod") and "AndMethod" in sys_.entries:
            used = [no for (no, _), r in zip(rule_lines, rules, strict=True)
                    if r.connective == "and" and sum(a is not None for a in r.antecedent) > 1]
            if used:
                raise self.error(used[0], "AND rule with AndMethod='', which defines no AND (supported: min, prod)")
        try:
            return FuzzySystem(
                inputs=inputs,
                outputs=outputs,
                rules=rules,
                kind=kind,
                and_method=and_method,
                or_method=or_method,
                implication=implication,
                aggregation=aggregation,
                defuzzification=defuzzification,
                no_fire=no_fire,
                quad_tol=quad_tol,
                name=name,
            )
        except ParameterError as exc:
            raise self.error(sys_.line, str(exc)) from None


def duplicate_names_note(inputs: tuple[LinguisticVariable, ...], outputs: tuple[LinguisticVariable, ...]) -> str:
    """'' if every name is unique; else one line naming the repeats and the labels that stand for them."""
    parts = []
    variables = inputs + outputs
    roles = [f"input {k + 1}" for k in range(len(inputs))] + [f"output {k + 1}" for k in range(len(outputs))]
    var_names = [v.name for v in variables]
    for name in dict.fromkeys(n for n in var_names if var_names.count(n) > 1):
        parts.append(f"variables {name!r} ×{var_names.count(name)}")
    for role, var in zip(roles, variables, strict=True):
        names = var.term_names
        for name in dict.fromkeys(n for n in names if names.count(n) > 1):
            parts.append(f"{role} {var.name!r} terms {name!r} ×{names.count(name)}")
    if not parts:
        return ""
    labels = unique_names(var_names)
    example = next((v.term_labels for v in variables if len(set(v.term_names)) < v.n_terms), labels)
    shown = ", ".join(example[:3]) + (", …" if len(example) > 3 else "")
    return (f"duplicate names ({'; '.join(parts)}): rules refer by index, so the system works; FLL export and "
            f"messages use unique labels, the k-th of a name getting _k ({shown})")


def warn_duplicate_names(
    path: str, inputs: tuple[LinguisticVariable, ...], outputs: tuple[LinguisticVariable, ...]
) -> None:
    """One :class:`~stablefuzzy.errors.DuplicateNameWarning` line when names repeat (MATLAB accepts it)."""
    note = duplicate_names_note(inputs, outputs)
    if note:
        warnings.warn(f"{path}: {note}", DuplicateNameWarning, stacklevel=4)


def load_fis(path: str | os.PathLike[str], *, no_fire: str | float = "raise", quad_tol: float = 1e-13) -> FuzzySystem:
    """Read a MATLAB ``.fis`` file (Mamdani or Sugeno) into a :class:`~stablefuzzy.fuzzy.system.FuzzySystem`.

    Parameters
    ----------
    path : path-like
        The ``.fis`` file (UTF-8, or Latin-1 if it is not valid UTF-8).
    no_fire : {"raise", "midpoint"} or float
        What :meth:`FuzzySystem.evaluate` does where no rule fires: raise
        :class:`~stablefuzzy.errors.NoRuleFiredError` (default), return the middle of the output range
        (``"midpoint"``, MATLAB's ``evalfis`` behaviour) or return the given number. Not stored in the file.
    quad_tol : float
        Tolerance of the adaptive-quadrature centroid for curved output terms (see ``FuzzySystem``) [-].

    Returns
    -------
    FuzzySystem

    Raises
    ------
    FisFormatError
        The file is malformed: missing section or key, unknown section, key or MF type, a non-numeric or
        non-finite number, a bad range, counts (NumInputs, NumOutputs, NumMFs, NumRules) that disagree with the
        contents, a rule naming an MF the variable does not have, unsupported features. The message names the
        file, the line and the problem.
    OSError
        The file cannot be read.
    """
    reader = _Reader(path)
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return reader.system(text, no_fire, quad_tol)


# -------------------------------------------------------------------- writing
def _num(x: float) -> str:
    """Shortest text that reads back to the same double (``repr`` of the Python float)."""
    return repr(float(x))


def _quoted(path: str, what: str, text: str) -> str:
    if "'" in text or "\n" in text or "\r" in text:
        raise FisFormatError(path, None, f"cannot write {what} {text!r}: quotes and line breaks are not allowed")
    return f"'{text}'"


def _fis_text(system: FuzzySystem, path: str) -> str:
    lines = [
        "[System]",
        f"Name={_quoted(path, 'system name', system.name)}",
        f"Type='{system.kind}'",
        "Version=2.0",
        f"NumInputs={system.n_inputs}",
        f"NumOutputs={system.n_outputs}",
        f"NumRules={len(system.rules)}",
        f"AndMethod='{system.and_method}'",
        f"OrMethod='{system.or_method}'",
        f"ImpMethod='{system.implication}'",
        f"AggMethod='{system.aggregation}'",
        f"DefuzzMethod='{system.defuzzification}'",
    ]
    for role, variables in (("Input", system.inputs), ("Output", system.outputs)):
        for k, var in enumerate(variables, start=1):
            lines += [
                "",
                f"[{role}{k}]",
                f"Name={_quoted(path, 'variable name', var.name)}",
                f"Range=[{_num(var.range[0])} {_num(var.range[1])}]",
                f"NumMFs={var.n_terms}",
            ]
            for t, term in enumerate(var.terms, start=1):
                params = " ".join(_num(p) for p in term.mf.params)
                lines.append(f"MF{t}={_quoted(path, 'term name', term.name)}:'{term.mf.matlab_name}',[{params}]")
    lines += ["", "[Rules]"]
    for rule in system.rules:
        ant = " ".join(
            "0" if a is None else str(-(a + 1) if neg else a + 1)
            for a, neg in zip(rule.antecedent, rule.negated, strict=True)
        )
        con = " ".join("0" if c is None else str(c + 1) for c in rule.consequent)
        lines.append(f"{ant}, {con} ({_num(rule.weight)}) : {1 if rule.connective == 'and' else 2}")
    return "\n".join(lines) + "\n"


def save_fis(system: FuzzySystem, path: str | os.PathLike[str]) -> None:
    """Write ``system`` as a MATLAB ``.fis`` file, atomically (temporary file, then rename).

    Floats are written with ``repr`` precision, so :func:`load_fis` gives back an equal system (given the same
    ``no_fire`` and ``quad_tol``, which the format does not hold).

    Parameters
    ----------
    system : FuzzySystem
        The system to write.
    path : path
        The ``.fis`` file (replaced whole or not at all).

    Raises
    ------
    FisFormatError
        A name contains a quote or a line break, which the format cannot hold.
    """
    text = _fis_text(system, str(path))
    with atomic_write(path) as fh:
        fh.write(text)
