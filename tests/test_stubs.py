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


def stub_defaults():
    """(owner, function) -> {parameter: the stub's default, as source text}."""
    found = {}

    def visit(owner, node):
        if isinstance(node, ast.ClassDef):
            for child in node.body:
                visit(node.name, child)
        elif isinstance(node, ast.FunctionDef):
            a = node.args
            positional = a.posonlyargs + a.args
            pairs = list(zip(positional[len(positional) - len(a.defaults):], a.defaults))
            pairs += [(p, d) for p, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
            found[(owner, node.name)] = {p.arg: ast.unparse(d) for p, d in pairs}

    for node in ast.parse((PACKAGE / "_core.pyi").read_text()).body:
        visit(None, node)
    return found


def test_a_parameter_whose_runtime_default_is_none_is_optional_in_the_stub():
    # mypy refuses an explicit None where the stub says `float = 0.9`
    import inspect

    wrong, checked = [], 0
    for (owner, name), defaults in stub_defaults().items():
        target = getattr(getattr(_core, owner), name, None) if owner else getattr(_core, name, None)
        try:
            runtime = inspect.signature(target)
        except (TypeError, ValueError):
            continue  # no text signature (a property, a class without one)
        for parameter in runtime.parameters.values():
            if parameter.default is None:
                checked += 1
                if defaults.get(parameter.name) != "None":
                    wrong.append(f"{owner + '.' if owner else ''}{name}({parameter.name}"
                                 f"={defaults.get(parameter.name, 'no default')})")
    assert checked > 30 and wrong == []
