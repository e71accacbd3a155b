"""The public API's shape (issue 24): every public function and class is documented, every parameter of a public
function is named in its docstring, and options are keyword-only — as python-control and Gymnasium check theirs."""

from __future__ import annotations

import inspect

import stablefuzzy as sf

#: Optional parameters allowed positionally: the natural second argument of a loader or designer.
POSITIONAL_OPTIONS = {("default_reference", "speed"), ("design_controllers", "spec"), ("load_params", "path"),
                      ("uniform_partition", "range")}


def _public():
    for name in sf.__all__:
        obj = getattr(sf, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield name, obj


def test_every_public_function_and_class_is_documented() -> None:
    undocumented = [name for name, obj in _public() if len((obj.__doc__ or "").strip()) < 20]
    assert undocumented == []


def _parameters():
    """(function name, its docstring, parameter) of every public function."""
    for name, obj in _public():
        if inspect.isfunction(obj):
            for p in inspect.signature(obj).parameters.values():
                yield name, obj.__doc__ or "", p


def test_every_parameter_of_a_public_function_is_named_in_its_docstring() -> None:
    missing = [f"{name}({p.name})" for name, doc, p in _parameters()
               if p.name not in doc and p.name not in ("args", "kwargs", "options")]
    assert missing == []


def test_options_are_keyword_only() -> None:
    positional = [f"{name}({p.name})" for name, _doc, p in _parameters()
                  if p.default is not inspect.Parameter.empty and p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
                  and (name, p.name) not in POSITIONAL_OPTIONS]
    assert positional == []
    assert len(list(_public())) > 20  # the lazy namespace really resolves
