"""The one comparison of calibration JSON documents the tests use."""

import json
import math


def check_same_document(left, right, rel=1e-12, path="$", ignore=()):
    """Asserts two JSON values have identical keys and strings and numbers within `rel` (relative;
    absolute near zero); `ignore` lists top-level members left out of the comparison."""
    if isinstance(left, str) and isinstance(right, str) and path == "$":
        left, right = json.loads(left), json.loads(right)
    if isinstance(left, dict):
        assert isinstance(right, dict), f"{path}: object against {type(right).__name__}"
        keys_left = set(left) - (set(ignore) if path == "$" else set())
        keys_right = set(right) - (set(ignore) if path == "$" else set())
        assert keys_left == keys_right, f"{path}: keys differ: {sorted(keys_left ^ keys_right)}"
        for key in keys_left:
            check_same_document(left[key], right[key], rel, f"{path}.{key}")
    elif isinstance(left, list):
        assert isinstance(right, list) and len(left) == len(right), f"{path}: lists differ in length"
        for index, (a, b) in enumerate(zip(left, right)):
            check_same_document(a, b, rel, f"{path}[{index}]")
    elif isinstance(left, bool) or left is None or isinstance(left, str):
        assert left == right, f"{path}: {left!r} != {right!r}"
    elif isinstance(left, (int, float)):
        assert isinstance(right, (int, float)) and not isinstance(right, bool), f"{path}: {right!r} is no number"
        assert math.isclose(left, right, rel_tol=rel, abs_tol=1e-300), f"{path}: {left!r} != {right!r}"
    else:
        raise AssertionError(f"{path}: unexpected {type(left).__name__}")
