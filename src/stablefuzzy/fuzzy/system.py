"""The immutable fuzzy system: ``evaluate((batch, n_in)) -> (batch, n_out)``.

A :class:`FuzzySystem` holds the inputs, outputs, rules and operators of a Mamdani or Sugeno system and
evaluates a whole batch at once. It is immutable: nothing is cached between calls, so the same object can be
shared by simulations, certificates and sweeps.

Inputs outside their range are **clipped** to it (the paper's normalised inputs saturate; MATLAB's choice
varies by version). Non-finite inputs raise ``ValueError`` naming the input. When nothing fires for some
input the ``no_fire`` policy decides: ``"raise"`` (default: :class:`~stablefuzzy.errors.NoRuleFiredError`),
``"midpoint"`` (the middle of the output range, as MATLAB) or a number (used as the output).

Fast exact path: when every output term is piecewise linear (triangles, trapezoids) and the implication is
``min`` or ``prod``, the centroid is computed in closed form by a compiled kernel. If in addition every input
term is piecewise linear, the kernel computes the memberships too, and when the rules form a complete AND
grid (one rule per combination of input terms, no NOT, no don't-care, as the paper's Table 1) it visits only
the combinations of non-zero terms (≤ 2 per input with triangular strong partitions, so ≤ 4 rules of 81).
The detection looks at the terms and rules themselves, so a system loaded from a ``.fis`` file gets it too.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._jit import notice_first_compilation
from stablefuzzy.errors import NoRuleFiredError, ParameterError
from stablefuzzy.fuzzy import _pl_kernel as kernel
from stablefuzzy.fuzzy import inference
from stablefuzzy.fuzzy._chunks import c_writeable
from stablefuzzy.fuzzy._exact import exact_defuzzify
from stablefuzzy.fuzzy._pl_bounds import mamdani_split_moments
from stablefuzzy.fuzzy._pl_integrate import AGG_MAX, AGG_PROBOR, AGG_SUM, AGG_SUM_PER_RULE
from stablefuzzy.fuzzy._strong import KernelRefused, StrongInputs, strong_evaluate, strong_inputs, strong_layout
from stablefuzzy.fuzzy.defuzzify import MAMDANI_METHODS, SUGENO_METHODS, defuzzify_sampled
from stablefuzzy.fuzzy.partitions import MAX_MAGNITUDE, LinguisticVariable, unique_names
from stablefuzzy.fuzzy.rules import Rule

__all__ = ["Compiled", "FuzzySystem"]

_AGG_CODES = {"max": AGG_MAX, "sum": AGG_SUM, "probor": AGG_PROBOR}
_MAX_GL = 64


class Compiled(NamedTuple):
    """Array form of a system (see :mod:`stablefuzzy.fuzzy._pl_kernel` for the layout)."""

    in_p: NDArray[np.float64]
    in_n: NDArray[np.int64]
    in_rng: NDArray[np.float64]
    ant: NDArray[np.int64]
    neg: NDArray[np.int64]
    is_or: NDArray[np.int64]
    wt: NDArray[np.float64]
    con: NDArray[np.int64]
    grid: NDArray[np.int64]
    strides: NDArray[np.int64]
    out_p: NDArray[np.float64]
    out_rng: NDArray[np.float64]
    ops: NDArray[np.int64]
    gl_x: NDArray[np.float64]
    gl_w: NDArray[np.float64]
    exact: bool
    inputs_pl: bool
    packed_f: NDArray[np.float64]
    packed_i: NDArray[np.int64]
    strong: bool
    strong_f: NDArray[np.float64]
    strong_i: NDArray[np.int64]
    strong_in: StrongInputs | None  # the closed form's input part (None: not built), reused by with_outputs


#: The arrays of :class:`Compiled` that depend on the inputs, rules and methods only (not on the outputs).
_INPUT_ARRAYS = ("in_p", "in_n", "in_rng", "ant", "neg", "is_or", "wt", "con", "grid", "strides", "ops", "gl_x", "gl_w")


def _trapezoids(variables: tuple[LinguisticVariable, ...], pl: bool) -> NDArray[np.float64]:
    max_terms = max(v.n_terms for v in variables)
    p = np.zeros((len(variables), max_terms, 4))
    if pl:
        for i, v in enumerate(variables):
            for t, term in enumerate(v.terms):
                xs, _ = term.mf.vertices()
                p[i, t] = (xs[0], xs[1], xs[-2], xs[-1])
    return p


def _run_kernel(c: Compiled, x: NDArray[np.float64], w: NDArray[np.float64], have_firing: bool) -> NDArray[np.float64]:
    return kernel.mamdani_evaluate(c_writeable(x), c_writeable(w), have_firing, c.packed_f, c.packed_i)


@dataclass(frozen=True, slots=True)
class FuzzySystem:
    """A Mamdani or Sugeno fuzzy inference system (paper eq. (10)-(11)).

    Attributes
    ----------
    inputs : tuple of LinguisticVariable
        Input variables (singleton fuzzification of each crisp input).
    outputs : tuple of LinguisticVariable
        Output variables (Sugeno: terms are Constant / Linear output functions).
    rules : tuple of Rule
        The rule base.
    kind : {"mamdani", "sugeno"}
        Inference type.
    and_method : {"min", "prod"}
    or_method : {"max", "probor"}
    implication : {"min", "prod"}
        Mamdani implication (clipping or scaling of the consequent set).
    aggregation : {"max", "sum", "probor"}
        Mamdani aggregation of the implied sets (``sum`` is the plain sum, as MATLAB).
    defuzzification : str
        Mamdani: centroid, area_weighted, bisector, mom, som, lom. Sugeno: wtaver, wtsum.
    no_fire : {"raise", "midpoint"} or float
        Policy when nothing fires (see module docstring).
    quad_tol : float
        Tolerance of the adaptive Gauss–Kronrod quadrature of each analytic piece (curved output terms), relative
        to the row's area (times the range for the moment): the defuzzified value is good to ≈ 2·quad_tol of the
        output range [-]; at most 1e-10. Non-convergence raises :class:`~stablefuzzy.fuzzy.defuzzify.QuadratureError`.
    name : str
        A label.
    """

    inputs: tuple[LinguisticVariable, ...]
    outputs: tuple[LinguisticVariable, ...]
    rules: tuple[Rule, ...]
    kind: str = "mamdani"
    and_method: str = "min"
    or_method: str = "max"
    implication: str = "min"
    aggregation: str = "max"
    defuzzification: str = "centroid"
    no_fire: str | float = "raise"
    quad_tol: float = 1e-13
    name: str = "fuzzy"
    compiled: Compiled = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "rules", tuple(self.rules))
        self._validate()
        object.__setattr__(self, "compiled", self._compile())

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle the definition only; unpickling builds the compiled arrays again, read-only.

        (Pickle hands arrays back writeable, and numba compiles a new signature of every kernel for a writeable
        packed system: 15–25 s in each worker process of a parallel design on a fresh installation.)
        """
        return (_from_fields, ({f.name: getattr(self, f.name) for f in fields(self) if f.init},))

    # ------------------------------------------------------------------ validation and compilation
    def _validate(self) -> None:
        def choose(key: str, value: Any, allowed: tuple[str, ...]) -> None:
            if value not in allowed:
                raise ParameterError(f"system {self.name!r}: {key} must be one of {allowed}, got {value!r}")

        choose("kind", self.kind, ("mamdani", "sugeno"))
        choose("and_method", self.and_method, ("min", "prod"))
        choose("or_method", self.or_method, ("max", "probor"))
        choose("implication", self.implication, ("min", "prod"))
        choose("aggregation", self.aggregation, ("max", "sum", "probor"))
        methods = MAMDANI_METHODS if self.kind == "mamdani" else SUGENO_METHODS
        choose("defuzzification", self.defuzzification, methods)
        if isinstance(self.no_fire, str):
            choose("no_fire", self.no_fire, ("raise", "midpoint"))
        elif not np.isfinite(float(self.no_fire)):
            raise ParameterError(f"system {self.name!r}: no_fire default must be finite, got {self.no_fire!r}")
        if not (0.0 < self.quad_tol <= 1e-10):
            raise ParameterError(f"system {self.name!r}: quad_tol must lie in (0, 1e-10], got {self.quad_tol}")
        if not self.inputs or not self.outputs:
            raise ParameterError(f"system {self.name!r}: needs at least one input and one output")
        self._validate_variables(self.inputs, outputs=False)
        self._validate_variables(self.outputs, outputs=True)
        n_in, n_out = len(self.inputs), len(self.outputs)
        sizes_in, sizes_out = [v.n_terms for v in self.inputs], [v.n_terms for v in self.outputs]
        for k, rule in enumerate(self.rules):  # (a synthesis builds ≈ 10³ systems of 81 rules: kept lean)
            if len(rule.antecedent) != n_in or len(rule.consequent) != n_out:
                raise ParameterError(
                    f"system {self.name!r}: rule {k + 1}: {len(rule.antecedent)} antecedent / "
                    f"{len(rule.consequent)} consequent entries for {n_in} inputs / {n_out} outputs"
                )
            for side, entries, sizes, variables in (("input", rule.antecedent, sizes_in, self.inputs),
                                                    ("output", rule.consequent, sizes_out, self.outputs)):
                for t, n, var in zip(entries, sizes, variables, strict=True):
                    if t is not None and t >= n:
                        raise ParameterError(f"system {self.name!r}: rule {k + 1}: {side} {var.name!r} has {n} "
                                             f"terms, rule names {t + 1}")

    def _validate_variables(self, variables: tuple[LinguisticVariable, ...], *, outputs: bool) -> None:
        """The checks of the inputs or of the outputs: a range (not needed by a Sugeno output), parameters
        within ±MAX_MAGNITUDE, output terms of the system's kind."""
        labels = self.variable_labels  # duplicate variable names are allowed (MATLAB refers to them by position):
        labels = labels[len(self.inputs):] if outputs else labels[:len(self.inputs)]  # messages use unique labels
        for var in variables:
            if var.is_empty_range and not (outputs and self.kind == "sugeno"):
                raise ParameterError(
                    f"system {self.name!r}: variable {var.name!r} has the empty range {list(var.range)}; only a "
                    "Sugeno output (whose range is not used) may"
                )
        for var, label in zip(variables, labels, strict=True):
            for term, term_label in zip(var.terms, var.term_labels, strict=True):
                if any(abs(p) > MAX_MAGNITUDE for p in term.mf.params):
                    raise ParameterError(
                        f"system {self.name!r}: variable {label!r} term {term_label!r} has a parameter beyond "
                        f"±{MAX_MAGNITUDE:g} (the centroid's moments would overflow): {list(term.mf.params)}"
                    )
                if outputs and (term.mf.matlab_name in ("constant", "linear")) != (self.kind == "sugeno"):
                    raise ParameterError(
                        f"system {self.name!r}: output {label!r} term {term_label!r} is "
                        f"{term.mf.matlab_name}, not allowed in a {self.kind} system"
                    )

    def with_outputs(self, outputs: tuple[LinguisticVariable, ...]) -> FuzzySystem:
        """This system with other output variables: equal to ``dataclasses.replace(self, outputs=outputs)``.

        Where every output keeps its number of terms (a synthesis moving the output centres builds ≈ 10³ such
        systems of 81 rules), only the outputs are checked and compiled; the checks and arrays of the inputs and
        rules are this system's (a test compares every compiled array with the full construction's).
        """
        outputs = tuple(outputs)
        if [v.n_terms for v in outputs] != [v.n_terms for v in self.outputs]:
            return replace(self, outputs=outputs)
        new = object.__new__(FuzzySystem)
        for f in fields(self):
            object.__setattr__(new, f.name, outputs if f.name == "outputs" else getattr(self, f.name))
        new._validate_variables(outputs, outputs=True)
        object.__setattr__(new, "compiled", new._compile(self.compiled))
        return new

    def _compile(self, same_inputs: Compiled | None = None) -> Compiled:
        """The array form; ``same_inputs``: a compiled system with these inputs, rules and methods, whose arrays
        that do not depend on the outputs are taken as they are (:meth:`with_outputs`)."""
        if same_inputs is not None:
            return self._pack(same_inputs._asdict())
        n_in, n_rules = len(self.inputs), len(self.rules)
        inputs_pl = all(v.piecewise_linear for v in self.inputs)
        # Gauss–Legendre nodes are only needed by probor aggregation.
        n_gl = min(_MAX_GL, max(2, (n_rules + 3) // 2)) if self.aggregation == "probor" else 1
        ant = np.array([[-1 if a is None else a for a in r.antecedent] for r in self.rules], dtype=np.int64)
        con = np.array([[-1 if c is None else c for c in r.consequent] for r in self.rules], dtype=np.int64)
        neg = np.array([[int(n) for n in r.negated] for r in self.rules], dtype=np.int64)
        ant = ant.reshape(n_rules, n_in)
        con = con.reshape(n_rules, len(self.outputs))
        neg = neg.reshape(n_rules, n_in)
        is_or = np.array([int(r.connective == "or") for r in self.rules], dtype=np.int64)
        wt = np.array([r.weight for r in self.rules], dtype=np.float64)
        sizes = np.array([v.n_terms for v in self.inputs], dtype=np.int64)
        strides = np.ones(n_in, dtype=np.int64)
        for i in range(n_in - 2, -1, -1):
            strides[i] = strides[i + 1] * sizes[i + 1]
        grid = np.zeros(0, dtype=np.int64)
        is_grid = (
            n_rules > 0 and not is_or.any() and not neg.any() and (ant >= 0).all() and int(np.prod(sizes)) <= 1 << 20
        )
        if is_grid:
            flat = ant @ strides
            if np.unique(flat).size == n_rules:
                grid = np.full(int(np.prod(sizes)), -1, dtype=np.int64)
                grid[flat] = np.arange(n_rules)
        agg = _AGG_CODES[self.aggregation]
        if self.defuzzification == "area_weighted":
            agg = AGG_SUM_PER_RULE
        ops = np.array(
            [
                int(self.and_method == "prod"),
                int(self.or_method == "probor"),
                int(self.implication == "prod"),
                agg,
            ],
            dtype=np.int64,
        )
        gl_x, gl_w = kernel.gauss_legendre_table(n_gl)
        return self._pack(dict(
            in_p=_trapezoids(self.inputs, inputs_pl),
            in_n=sizes,
            in_rng=np.array([v.range for v in self.inputs], dtype=np.float64),
            ant=ant,
            neg=neg,
            is_or=is_or,
            wt=wt,
            con=con,
            grid=grid,
            strides=strides,
            ops=ops,
            gl_x=gl_x,
            gl_w=gl_w,
            inputs_pl=inputs_pl,
        ))

    def _pack(self, common: dict[str, Any]) -> Compiled:
        """The compiled system from the arrays of its inputs and rules (``common``; other keys are ignored): the
        outputs' arrays, the packed kernel arrays and the closed form's layout."""
        n_rules = len(self.rules)
        outputs_pl = self.kind == "mamdani" and all(v.piecewise_linear for v in self.outputs)
        exact = (
            outputs_pl
            and self.defuzzification in ("centroid", "area_weighted")
            and (self.aggregation != "probor" or (n_rules + 3) // 2 <= _MAX_GL)
        )
        arrays: dict[str, NDArray[Any]] = {name: common[name] for name in _INPUT_ARRAYS}
        arrays["out_p"] = _trapezoids(self.outputs, outputs_pl)
        arrays["out_rng"] = np.array([v.range for v in self.outputs], dtype=np.float64)
        packed_f, packed_i = kernel.pack(**arrays)
        inputs = common.get("strong_in")
        if exact and inputs is None:
            inputs = strong_inputs(self, arrays["grid"], arrays["strides"])
        layout = strong_layout(self, arrays["grid"], arrays["strides"], inputs) if exact and inputs else None
        strong_f, strong_i = layout if layout is not None else (np.zeros(0), np.zeros(0, dtype=np.int64))
        packed = dict(packed_f=packed_f, packed_i=packed_i, strong_f=strong_f, strong_i=strong_i)
        held = (*arrays.values(), *packed.values(), *(inputs[1:] if inputs is not None else ()))
        for a in held:  # immutable system: every array it holds is read-only
            a.flags.writeable = False
        return Compiled(**arrays, **packed, exact=exact, inputs_pl=bool(common["inputs_pl"]),
                        strong=layout is not None, strong_in=inputs)

    # ------------------------------------------------------------------ properties
    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
        return len(self.outputs)

    @property
    def variable_labels(self) -> tuple[str, ...]:
        """Input then output names made unique (:func:`~stablefuzzy.fuzzy.partitions.unique_names`)."""
        return unique_names(v.name for v in self.inputs + self.outputs)

    @property
    def is_exact(self) -> bool:
        """True when :meth:`evaluate` computes the centroid in closed form (compiled kernel)."""
        return self.compiled.exact

    @property
    def uses_rule_grid(self) -> bool:
        """True when the rules form a complete AND grid and only active combinations are visited."""
        return self.compiled.inputs_pl and self.compiled.grid.size > 0

    @property
    def uses_strong_partitions(self) -> bool:
        """True when the closed form for strong triangular partitions applies (:mod:`~stablefuzzy.fuzzy._strong`)."""
        return self.compiled.strong

    # ------------------------------------------------------------------ evaluation
    def _prepare(self, x: ArrayLike) -> tuple[NDArray[np.float64], bool]:
        arr = np.asarray(x, dtype=np.float64)
        single = arr.ndim == 1
        if single:
            arr = arr.reshape(1, -1)
        if arr.ndim != 2 or arr.shape[1] != len(self.inputs):
            raise ParameterError(
                f"system {self.name!r}: inputs must have shape ({len(self.inputs)},) or (batch, "
                f"{len(self.inputs)}), got {np.shape(x)}"
            )
        if not np.isfinite(arr).all():
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise ParameterError(
                f"system {self.name!r}: input {self.inputs[bad[1]].name!r} is not finite "
                f"({arr[bad[0], bad[1]]!r} at batch index {bad[0]})"
            )
        return arr, single

    def clip_inputs(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inputs clipped to their ranges (what the system evaluates)."""
        rng = self.compiled.in_rng
        return np.clip(x, rng[:, 0], rng[:, 1])

    def evaluate(self, x: ArrayLike, *, resolution: int | None = None) -> NDArray[np.float64]:
        """Crisp outputs for crisp inputs (singleton fuzzification).

        Parameters
        ----------
        x : array_like, shape (n_in,) or (batch, n_in)
            Crisp inputs, in the units of the input variables; clipped to their ranges.
        resolution : int, optional
            Sample the output range on this many points and defuzzify the samples, as MATLAB's ``evalfis``
            (101 there) — for comparisons. Default: exact for every method (closed form for piecewise-linear
            terms; analytic pieces integrated to ``quad_tol`` for curved ones).

        Returns
        -------
        ndarray, shape (n_out,) or (batch, n_out)
        """
        notice_first_compilation()
        c = self.compiled
        if c.strong and resolution is None:
            try:
                return strong_evaluate(c_writeable(np.asarray(x, dtype=np.float64)), c.strong_f, c.strong_i)
            except KernelRefused:
                pass  # the checked path below names the culprit (shape, non-finite input, nothing fired)
        arr, single = self._prepare(x)
        if c.exact and resolution is None:
            if c.inputs_pl:
                out = _run_kernel(c, arr, c.wt[None, :], False)
            else:
                out = _run_kernel(c, arr[:1], inference.firing_strengths(self, self.clip_inputs(arr)), True)
        else:
            out = self._evaluate_general(arr, resolution)
        if np.isnan(out).any():
            out = self._apply_no_fire(out, arr)
        return out[0] if single else out

    def _evaluate_general(self, arr: NDArray[np.float64], resolution: int | None) -> NDArray[np.float64]:
        xc = self.clip_inputs(arr)
        w = inference.firing_strengths(self, xc)
        if self.kind == "sugeno":
            return inference.sugeno_outputs(self, xc, w)
        if resolution is not None and (not isinstance(resolution, int | np.integer) or resolution < 2):
            raise ParameterError(f"system {self.name!r}: resolution must be an integer ≥ 2, got {resolution!r}")
        out = np.empty((arr.shape[0], len(self.outputs)))
        for o, var in enumerate(self.outputs):
            if resolution is None:
                out[:, o] = exact_defuzzify(self, w, o, self.defuzzification, self.quad_tol)
            else:
                y = np.linspace(*var.range, resolution)
                out[:, o] = defuzzify_sampled(self.defuzzification, y, self._aggregate_for_defuzz(w, o, y))
        return out

    def _aggregate_for_defuzz(self, w: NDArray[np.float64], output: int, y: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.defuzzification == "area_weighted":  # eq. (11): centre of sums of the implied sets
            return inference.aggregate(self, w, output, y, aggregation="sum")
        return inference.aggregate(self, w, output, y)

    def _apply_no_fire(self, out: NDArray[np.float64], arr: NDArray[np.float64]) -> NDArray[np.float64]:
        bad = np.isnan(out)
        if isinstance(self.no_fire, str) and self.no_fire == "raise":
            b, o = np.argwhere(bad)[0]
            raise NoRuleFiredError(
                f"system {self.name!r}: no rule fired for output {self.variable_labels[self.n_inputs + o]!r} at input "
                f"{arr[b].tolist()} (batch index {b}); set no_fire='midpoint' or a default value"
            )
        if isinstance(self.no_fire, str):  # midpoint
            fill = self.compiled.out_rng.mean(axis=1)
        else:
            fill = np.full(len(self.outputs), float(self.no_fire))
        return np.where(bad, fill[None, :], out)

    def split_moments(self, firing: ArrayLike) -> NDArray[np.float64]:
        """∫μ and ∫yμ of each aggregated output set below and above zero, from rule firing strengths.

        Parameters
        ----------
        firing : array_like, shape (batch, n_rules)
            Weighted firing strength of every rule (as :meth:`firing_strengths` returns), in [0, 1].

        Returns
        -------
        ndarray, shape (batch, n_out, 4)
            (A₋, M₋, A₊, M₊): area and first moment over [lo, min(0, hi)] and over [max(0, lo), hi]; the
            centroid is (M₋ + M₊)/(A₋ + A₊). Exact (closed form); only for :attr:`is_exact` Mamdani systems.
        """
        if not self.compiled.exact:
            raise ParameterError(f"system {self.name!r}: split moments need piecewise-linear output terms")
        w = np.ascontiguousarray(np.atleast_2d(np.asarray(firing, dtype=np.float64)))
        if w.shape[1] != len(self.rules):
            raise ParameterError(f"system {self.name!r}: firing must have {len(self.rules)} columns, got {w.shape}")
        return mamdani_split_moments(c_writeable(w), self.compiled.packed_f, self.compiled.packed_i)

    # ------------------------------------------------------------------ introspection
    def firing_strengths(self, x: ArrayLike) -> NDArray[np.float64]:
        """Weighted firing strength of every rule: (n_rules,) or (batch, n_rules)."""
        arr, single = self._prepare(x)
        w = inference.firing_strengths(self, self.clip_inputs(arr))
        return w[0] if single else w

    def aggregated_output(
        self, x: ArrayLike, *, output: int = 0, resolution: int = 1001
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The aggregated output set sampled for plotting: ``(y, mu)`` with mu (n_y,) or (batch, n_y)."""
        if self.kind != "mamdani":
            raise ParameterError(f"system {self.name!r}: a Sugeno system has no aggregated output set")
        arr, single = self._prepare(x)
        w = inference.firing_strengths(self, self.clip_inputs(arr))
        lo, hi = self.outputs[output].range
        y = np.linspace(lo, hi, resolution)
        mu = inference.aggregate(self, w, output, y)
        return y, (mu[0] if single else mu)


def _from_fields(values: dict[str, Any]) -> FuzzySystem:
    """The system of these init fields (what :meth:`FuzzySystem.__reduce__` pickles)."""
    return FuzzySystem(**values)
