"""The package's surface: everything documented, the stubs cover it, the version is the crate's."""

import ast
import inspect
from pathlib import Path

import trifocal_servo as ts

STUBS = Path(__file__).resolve().parents[1] / "trifocal_servo" / "_native.pyi"


def test_every_public_name_has_a_docstring():
    for name in ts.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(ts, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if not attr.startswith("_") and callable(member):
                    assert getattr(obj, attr).__doc__, f"{name}.{attr}"


def test_the_stubs_declare_every_public_name():
    tree = ast.parse(STUBS.read_text())
    declared = {
        node.name for node in tree.body if isinstance(node, (ast.ClassDef, ast.FunctionDef))
    }
    declared |= {t.target.id for t in tree.body if isinstance(t, ast.AnnAssign)}
    assert set(ts.__all__) <= declared, set(ts.__all__) - declared


def test_the_stubs_match_the_signatures():
    tree = ast.parse(STUBS.read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    for name, node in functions.items():
        stub = [a.arg for a in node.args.args] + ([node.args.kwarg.arg] if node.args.kwarg else [])
        real = list(inspect.signature(getattr(ts, name)).parameters)
        assert stub == real, name
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name in ("LiveSession", "Camera", "SimulatedCamera"):
        init = next(n for n in classes[name].body if getattr(n, "name", "") == "__init__")
        stub = [a.arg for a in init.args.args][1:]
        real = list(inspect.signature(getattr(ts, name)).parameters)
        assert stub == real, name


def test_version():
    assert ts.__version__ == "0.1.0"
    assert ts.simulate.__module__ in ("trifocal_servo", "trifocal_servo._native")
