"""The rules of the house (docs/architecture.md), checked on the source with ``ast``:

- the layers, from the bottom: errors and version; ``model``; the modal core ``modal``;
  ``engines``; ``solvers``; ``measured`` and ``studies``; ``api``; the faces ``report``,
  ``viewer``; ``cli``; the package root. A module imports only from its own layer or below
  (function-local imports count: a late import dodges nothing);
- at most six modules flat at the top of the package;
- no import cycle between the modules of ``bs_pin``;
- no module imports another module's private (``_name``) helpers, nor reaches them as
  ``module._name``;
- nothing outside ``bs_pin.cli`` imports it, and the command modules do not import each other
  (only ``cli.options``; ``cli.main`` is the registry);
- no module imports the package root ``bs_pin`` (the public facade sits on top of everything).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "bs_pin"


def module_name(path: Path) -> str:
    parts = ("bs_pin",) + path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in SRC.rglob("*.py")}


def is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py" if name in MODULES else False


def resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` names."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package(module):
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(module: str) -> list[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) of every bs_pin import in ``module``."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names if a.name.split(".")[0] == "bs_pin"]
        elif isinstance(node, ast.ImportFrom):
            target = resolve(module, node)
            if target.split(".")[0] != "bs_pin":
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.append((sub, None, node.lineno) if sub in MODULES else (target, alias.name, node.lineno))
    return out


def graph() -> dict[str, set[str]]:
    return {m: {target for target, _, _ in imports(m) if target in MODULES and target != m} for m in MODULES}


def test_the_source_tree_is_found() -> None:
    assert {"bs_pin.model.layout", "bs_pin.modal", "bs_pin.cli.main", "bs_pin.engines.lumped"} <= set(MODULES)


LAYERS = (  # from the bottom; a module imports only from its own layer or below
    ("bs_pin.errors", "bs_pin.version"),
    ("bs_pin.model",),
    ("bs_pin.modal",),
    ("bs_pin.engines",),
    ("bs_pin.solvers",),
    ("bs_pin.measured", "bs_pin.studies"),
    ("bs_pin.report", "bs_pin.viewer"),
    ("bs_pin.cli",),
    ("bs_pin",),
)


def layer_of(module: str) -> int:
    """The layer of a module: that of the longest package or module of LAYERS that holds it."""
    best, level = "", None
    for i, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > len(best):
                best, level = name, i
    assert level is not None, f"{module} is in no layer of LAYERS"
    return level


def test_every_module_has_a_layer() -> None:
    for module in MODULES:
        layer_of(module)
    assert layer_of("bs_pin.model.layout") < layer_of("bs_pin.modal") < layer_of("bs_pin.engines.lumped")
    assert layer_of("bs_pin") == len(LAYERS) - 1


@pytest.mark.slow
def test_no_module_imports_a_higher_layer() -> None:
    bad = [f"{MODULES[m].relative_to(SRC)}:{line} ({LAYERS[layer_of(m)][0]}) imports {target} "
           f"({LAYERS[layer_of(target)][0]}, above it)"
           for m in MODULES for target, _, line in imports(m) if layer_of(target) > layer_of(m)]
    assert not bad, "\n".join(bad)


def test_the_layer_rule_catches_an_upward_import(tmp_path) -> None:
    """The rule's own check: an import of the CLI from the model layer is seen (also as a
    function-local import)."""
    tree = ast.parse("def f():\n    from ..cli.main import main\n")
    node = next(n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom))
    target = resolve("bs_pin.model.layout", node)
    assert target == "bs_pin.cli.main" and layer_of(target) > layer_of("bs_pin.model.layout")


def test_at_most_six_modules_flat_at_the_top() -> None:
    flat = sorted(p.name for p in SRC.glob("*.py"))
    assert len(flat) <= 6, flat


# one meaning per name: a public class or function is defined in one module, except
TWINS = {  # the engines' deliberate twins (independent derivations of one quantity) ...
    "mass_matrix", "stiffness_matrix", "load_vector",
    "register", "run",  # ... every command's entry points (cli/main.py's registry calls them)
    "main",  # the two programs: bs-pin (cli.main) and the live viewer's server (viewer.serve)
}


def test_no_public_name_is_defined_in_two_modules() -> None:
    where: dict[str, list[str]] = {}
    for module, path in MODULES.items():
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
                where.setdefault(node.name, []).append(module)
    twice = {n: m for n, m in where.items() if len(m) > 1 and n not in TWINS}
    assert not twice, twice


def test_no_alias_spellings_of_the_observables() -> None:
    """The public API's spelling everywhere: feed_mode_hz, static_axial_stiffness_n_per_m."""
    bad = [f"{p.relative_to(SRC)}:{i}" for p in MODULES.values()
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), start=1)
           if re.search(r"\bfeed_frequency_hz\b|\bstatic_stiffness_n_per_m\b", line)]
    assert not bad, bad


def find_cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every back edge of a depth-first search, as the cycle it closes."""
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [])
    return cycles


def test_no_import_cycles() -> None:
    cycles = find_cycles(graph())
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


@pytest.mark.slow
def test_no_private_names_of_other_modules() -> None:
    bad = []
    for module in MODULES:
        for target, name, line in imports(module):
            if name is not None and name.startswith("_") and not name.startswith("__") and target != module:
                bad.append(f"{MODULES[module].relative_to(SRC)}:{line} imports {target}.{name}")
        tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
        aliases = {}  # local name -> bs_pin module it stands for
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and resolve(module, node).startswith("bs_pin"):
                for alias in node.names:
                    sub = f"{resolve(module, node)}.{alias.name}"
                    if sub in MODULES:
                        aliases[alias.asname or alias.name] = sub
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                bad.append(f"{MODULES[module].relative_to(SRC)}:{node.lineno} uses "
                           f"{aliases[node.value.id]}.{node.attr}")
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_nothing_imports_the_cli_and_commands_do_not_import_each_other() -> None:
    bad = []
    shared = {"bs_pin.cli.options", "bs_pin.cli.interrupts"}  # what every command may use
    commands = {m for m in MODULES if m.startswith("bs_pin.cli.")} - {"bs_pin.cli.main", "bs_pin.cli.__main__"} - shared
    for module in MODULES:
        for target, _, line in imports(module):
            if not target.startswith("bs_pin.cli") or target == "bs_pin.cli":
                continue
            where = f"{MODULES[module].relative_to(SRC)}:{line}"
            if not module.startswith("bs_pin.cli"):
                bad.append(f"{where}: the library imports {target}")
            elif module in commands and target not in shared:
                bad.append(f"{where}: command {module} imports {target}")
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_nothing_imports_the_package_root() -> None:
    bad = [f"{MODULES[m].relative_to(SRC)}:{line}" for m in MODULES if m != "bs_pin"
           for target, name, line in imports(m) if target == "bs_pin" and name is not None]
    assert not bad, "these import the public facade bs_pin itself: " + ", ".join(bad)


@pytest.mark.parametrize("module", sorted(m for m in MODULES if not m.startswith("bs_pin.cli")))
def test_library_messages_name_no_command_line_flag(module: str) -> None:
    """Below the faces, a message says ``jobs``, not ``--jobs``: the library is also called
    from Python, where there are no flags (a flag name may be passed in by the caller)."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and node.exc is not None:
            for sub in ast.walk(node.exc):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str) and " --" in f" {sub.value}":
                    bad.append(f"line {node.lineno}: {sub.value!r}")
    assert not bad, "\n".join(bad)


def test_the_checks_would_see_a_cycle_and_a_private_import() -> None:
    """The checker itself bites: a three-module cycle is found, a tree is not; a relative
    import resolves to the module it names."""
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
    node = ast.parse("from ..model.layout import _bound").body[0]
    assert isinstance(node, ast.ImportFrom) and resolve("bs_pin.cli.options", node) == "bs_pin.model.layout"
