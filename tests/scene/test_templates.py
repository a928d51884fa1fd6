"""The ``templates`` parameter kind: placeholders substituted in strings only, nothing evaluated."""

from __future__ import annotations

import pytest

from hcsp.core.params import ParamSpec
from hcsp.scene import SceneError
from hcsp.scene.checker import Checker, substitute


def test_placeholders_are_replaced_in_string_values_only() -> None:
    ck = Checker("s.yaml")
    raw = {"type": "seq", "{block}": "{block}", "n": 3, "flag": True, "x": 0.5,
           "children": [{"args": {"object": "{Block}", "label": "{{block}} is {block}!"}}]}
    out = substitute(raw, {"block": "C"}, "hierarchy.params.operators.Grasp", ck)
    assert out == {"type": "seq", "{block}": "C", "n": 3, "flag": True, "x": 0.5,
                   "children": [{"args": {"object": "C", "label": "{block} is C!"}}]}
    assert raw["children"][0]["args"]["object"] == "{Block}"  # the template is not changed


def test_an_unknown_placeholder_fails_at_its_key_path() -> None:
    ck = Checker("s.yaml")
    raw = {"children": [{"params": {"args": {"object": "{blok}"}}}]}
    with pytest.raises(SceneError) as info:
        substitute(raw, {"block": "C"}, "hierarchy.params.operators.Grasp", ck)
    assert str(info.value) == ("s.yaml: hierarchy.params.operators.Grasp.children[0].params.args"
                               ".object: unknown placeholder {blok} (known: block)")


def test_text_that_looks_like_code_stays_text() -> None:
    ck = Checker("s.yaml")
    out = substitute({"a": "{__import__('os')}"}, {"__import__('os')": "no"}, "p", ck)
    assert out == {"a": "no"}  # looked up as a name, never evaluated
    with pytest.raises(SceneError, match="unknown placeholder"):
        substitute({"a": "{1+1}"}, {}, "p", ck)


def test_the_kind_checks_its_container() -> None:
    spec = ParamSpec("operators", "templates")
    assert spec.check({"A": {"type": "hand"}}) == {"A": {"type": "hand"}}
    with pytest.raises(ValueError, match="a mapping of names to action templates"):
        spec.check(["A"])
