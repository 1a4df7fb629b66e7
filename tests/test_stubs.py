"""The type stubs: `_core.pyi` names every public function, class, method
and property of the extension module, and `py.typed` ships with them."""

import ast
import pathlib

import hsa
from hsa import _core

PACKAGE = pathlib.Path(hsa.__file__).parent


def stubbed():
    """Top-level names of the stub, each with the names its class body defines."""
    names = {}
    for node in ast.parse((PACKAGE / "_core.pyi").read_text()).body:
        if isinstance(node, ast.ClassDef):
            names[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)
            }
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = set()
        elif isinstance(node, ast.AnnAssign):
            names[node.target.id] = set()
    return names


def test_the_stub_names_everything_public():
    stub = stubbed()
    missing = []
    for name in dir(_core):
        if name.startswith("_"):
            continue
        if name not in stub:
            missing.append(name)
            continue
        value = getattr(_core, name)
        if isinstance(value, type) and not issubclass(value, BaseException):
            missing += [f"{name}.{m}" for m in vars(value) if not m.startswith("_") and m not in stub[name]]
    assert missing == []


def test_the_package_is_typed():
    assert (PACKAGE / "py.typed").is_file() and (PACKAGE / "_core.pyi").is_file()
