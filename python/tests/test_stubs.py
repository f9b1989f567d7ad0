"""The wheel ships its type stubs (PEP 561): `accelcal.pyi` and the `py.typed` marker beside the
module, and the stubs name every public function and class the module has."""

import ast
import importlib.util
import types
from pathlib import Path

import accelcal

STUB = Path(__file__).resolve().parents[1] / "accelcal.pyi"


def installed_files():
    spec = importlib.util.find_spec("accelcal")
    assert spec is not None and spec.origin is not None
    return Path(spec.origin).parent


def test_the_wheel_has_the_stub_and_py_typed():
    folder = installed_files()
    names = {p.name for p in folder.iterdir()}
    assert "py.typed" in names, f"no py.typed in {sorted(names)}"
    assert "__init__.pyi" in names or "accelcal.pyi" in names, f"no stub in {sorted(names)}"


def stub_names():
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names


def test_the_stub_names_every_public_name_of_the_module():
    # The native extension module itself (accelcal.accelcal) is the package's inside, not its API.
    public = {
        name
        for name in dir(accelcal)
        if not name.startswith("_") and not isinstance(getattr(accelcal, name), types.ModuleType)
    }
    missing = public - stub_names()
    assert not missing, f"in the module but not in accelcal.pyi: {sorted(missing)}"
