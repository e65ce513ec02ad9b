"""The house rules: the dependency rule of ``src/tendril/__init__.py`` checked on the source (an AST
test over every import, module-level and lazy), no import circles, and the public names of 0.1.0
still importable from their old module paths (``tests/reference/api_v0.1.json``, recorded from
the code before the re-housing)."""

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "tendril"
BASE = {"_validate", "_io", "_version", "_frozen"}
BELOW_ORBITS = BASE | {"model", "helices", "geometry", "numerics", "continuation"}
#: layer -> the layers (first component under tendril) it may import
ALLOWED = {
    "_validate": set(), "_io": set(), "_version": set(), "_frozen": set(),
    "model": BASE,
    "helices": BASE | {"model"},
    "geometry": BASE | {"model"},
    "numerics": BASE | {"model", "helices"},
    "continuation": {"_validate"},
    "orbits": BELOW_ORBITS,
    "normal_forms": BELOW_ORBITS | {"orbits"},
    "finite": BELOW_ORBITS | {"orbits"},
    "sweep": BELOW_ORBITS | {"orbits", "finite"},
    "explore": BELOW_ORBITS | {"orbits", "normal_forms", "finite", "figures"},
    "figures": BELOW_ORBITS | {"orbits", "normal_forms", "finite"},
    "cli": BELOW_ORBITS | {"orbits", "normal_forms", "finite", "figures", "_cli", "explore", "sweep"},
    "_cli": BELOW_ORBITS | {"orbits", "normal_forms", "finite", "figures", "_cli", "explore", "sweep"},
    "__main__": {"cli"},
    "__init__": BELOW_ORBITS | {"orbits", "normal_forms"},
}


def _modules() -> dict[str, Path]:
    out = {}
    for p in SRC.rglob("*.py"):
        parts = p.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" and len(parts) > 1 else parts)
        out[name] = p
    return out


def _imports(name: str, path: Path) -> list[tuple[str, int, bool]]:
    """(imported tendril module, line, at module level) for every import in the file."""
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".") if pkg else []
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.split(".")[0] == "tendril":
                mod = node.module.partition(".")[2]
            else:
                continue
            targets = [f"{mod}.{a.name}".strip(".") if not node.module else mod for a in node.names]
            found += [(t, node.lineno, id(node) in top) for t in targets]
        elif isinstance(node, ast.Import):
            found += [(a.name.partition(".")[2], node.lineno, id(node) in top) for a in node.names
                      if a.name.split(".")[0] == "tendril"]
    return found


def _layer(module: str) -> str:
    if module in ("", "__init__"):
        return "__init__"
    return module.split(".")[0]


def _allowed(src: str, target: str) -> bool:
    a, b = _layer(src), _layer(target)
    if a == b or target == "_version":
        return True
    rules = ALLOWED[a]
    return b in rules or any(target == r or target.startswith(r + ".") for r in rules if "." in r)


MODULES = _modules()


def test_every_layer_is_named_in_the_rule():
    assert {_layer(m) for m in MODULES} <= set(ALLOWED)


def test_dependency_rule():
    bad = []
    for name, path in MODULES.items():
        for target, line, _ in _imports(name, path):
            if target and not _allowed(name, target):
                bad.append(f"{path.relative_to(SRC)}:{line} {name} -> {target}")
    assert not bad, "imports against the dependency rule:\n" + "\n".join(bad)


def test_kernels_are_imported_only_by_the_numerical_methods():
    bad = [f"{p.relative_to(SRC)}:{line}" for name, p in MODULES.items() for t, line, _ in _imports(name, p)
           if t.startswith("numerics.kernels") and not name.startswith("numerics")]
    assert not bad


def test_no_import_circles():
    """Module-level imports form a DAG (a package imports its own submodules only downwards)."""
    graph = {name: set() for name in MODULES}
    for name, path in MODULES.items():
        for target, _, top in _imports(name, path):
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if top and target and target != name and not name.startswith(target + "."):
                graph[name].add(target)
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                pytest.fail("import circle: " + " -> ".join(stack[stack.index(m):] + [m]))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)


API = json.loads((Path(__file__).parent / "reference" / "api_v0.1.json").read_text())


@pytest.mark.parametrize("old", sorted(k for k in API if not k.startswith("_") and k != "tendril"))
def test_old_module_paths_keep_their_names(old):
    mod = importlib.import_module(f"tendril.{old}")
    missing = [n for n in API[old] if not hasattr(mod, n)]
    assert not missing, f"tendril.{old} lost {missing}"


def test_top_level_names_kept():
    import tendril

    assert set(API["tendril"]) <= set(tendril.__all__)
    for n in API["tendril"]:
        getattr(tendril, n)


def test_old_paths_are_the_moved_modules():
    import tendril.numerics.shooting
    import tendril.shooting

    assert tendril.shooting is tendril.numerics.shooting
    assert tendril.numerics.shooting.__spec__.name == "tendril.numerics.shooting"
    code = "import tendril._kernels as kn, tendril.numerics.kernels as k2; assert kn is k2"
    subprocess.run([sys.executable, "-c", code], check=True)
