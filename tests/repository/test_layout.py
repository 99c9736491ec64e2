"""The house rules that a reader relies on: the stages stand in order and each imports only
the stages below it, no module imports one that imports it back (Rust `crate::` paths and
Python imports alike), and functions short enough to read at once."""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
LONGEST = 60

#: The stages, bottom to top: each may import only itself and those before it. On both
#: sides each stage is one folder under its own name; the figures, the 3-D view and the
#: command line stand above them on the Python side only.
STAGES = ("kinematics", "lumped", "stability", "robot", "simulation", "control", "planning")
PYTHON_TOP = ("plots", "view", "cli")
#: What every stage may use: the crate's error, its names and numerics in Rust; the shared
#: argument checks and the compiled core in Python.
GROUND = {"rust": ("error", "names", "numerics"), "python": ("_checks", "_core")}
#: What stands above every stage: the bindings in Rust; the package face and the entry
#: point in Python.
FACE = {"rust": ("python",), "python": ("", "__main__")}


def _code(text: str) -> str:
    """Rust source without its comments."""
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def _rust_modules() -> dict[str, pathlib.Path]:
    src = ROOT / "src"
    out = {}
    for path in src.rglob("*.rs"):
        parts = path.relative_to(src).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "mod" else parts
        if parts not in (("lib",), ("main",)):
            out["::".join(parts)] = path
    return out


def _rust_graph() -> dict[str, set[str]]:
    modules = _rust_modules()
    graph = {}
    for name, path in modules.items():
        # A file's unit tests (its last item) use the crate as a client does.
        code = _code(path.read_text()).split("#[cfg(test)]\nmod tests")[0]
        used = set()
        for m in re.finditer(r"crate::((?:\w+::)*\w+)", code):
            parts = m.group(1).split("::")
            # The longest module path that the reference starts with.
            for k in range(len(parts), 0, -1):
                if "::".join(parts[:k]) in modules:
                    used.add("::".join(parts[:k]))
                    break
        # `use super::...` outside tests, from a submodule, reaches the parent.
        graph[name] = {u for u in used if u != name and not name.startswith(u + "::") and not u.startswith(name + "::")}
    return graph


def _python_modules(pkg: pathlib.Path) -> dict[str, pathlib.Path]:
    """The package's modules by dotted name (``rotchain.planning.planner``), its
    subpackages' ``__init__`` under the subpackage's own name; a compiled module by its stub."""
    out = {}
    for path in [*pkg.rglob("*.py"), *pkg.rglob("*.pyi")]:
        parts = (pkg.name, *path.relative_to(pkg).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _python_graph(pkg: pathlib.Path = ROOT / "python" / "rotchain") -> dict[str, set[str]]:
    """Which of the package's modules each one imports, relative imports of any level and
    absolute ones alike."""
    modules = _python_modules(pkg)
    graph = {}
    for name, path in modules.items():
        # A relative import counts from the module's package (a package's own __init__ is its package).
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        used = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    # Each dot beyond the first climbs one package; beyond the top is outside.
                    parts = package.split(".")
                    if node.level > len(parts):
                        continue
                    base = ".".join(parts[: len(parts) - node.level + 1])
                    origin = f"{base}.{node.module}" if node.module else base
                else:
                    origin = node.module or ""
                # `from x import y` imports the module x.y when there is one, else x.
                targets = [f"{origin}.{a.name}" for a in node.names]
                used.update(t if t in modules else origin for t in targets)
            elif isinstance(node, ast.Import):
                used.update(a.name for a in node.names)
        graph[name] = {u for u in used if u in modules} - {name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return trail[trail.index(nxt):] + [nxt] if nxt in trail else [node, nxt]
            if nxt not in state:
                found = visit(nxt, trail + [nxt])
                if found:
                    return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node, [node])
            if found:
                return found
    return None


@pytest.mark.parametrize("language", ["rust", "python"])
def test_no_module_imports_one_that_imports_it_back(language):
    # The package face imports everything and nothing imports it back but the entry point.
    graph = _rust_graph() if language == "rust" else {k: v for k, v in _python_graph().items() if k not in ("rotchain", "rotchain.__main__")}
    assert _cycle(graph) is None, f"import cycle: {' -> '.join(_cycle(graph))}"


def _rank(language: str, module: str) -> float:
    """Where ``module`` stands in the stage order: the ground below every stage, then the
    stages in order, then the face above them all."""
    head = module.split("::")[0] if language == "rust" else (module.split(".") + [""])[1]
    if head in GROUND[language]:
        return -1
    if head in FACE[language]:
        return float("inf")
    order = STAGES + (PYTHON_TOP if language == "python" else ())
    assert head in order, f"{module} stands in no stage: each module belongs to one of {order}"
    return order.index(head)


def _upward(language: str, graph: dict[str, set[str]]) -> list[str]:
    """Every import of ``graph`` that runs from a stage to one above it."""
    return sorted(f"{a} -> {b}" for a, used in graph.items() for b in used if _rank(language, b) > _rank(language, a))


@pytest.mark.parametrize("language", ["rust", "python"])
def test_each_stage_imports_only_the_stages_below_it(language):
    graph = _rust_graph() if language == "rust" else _python_graph()
    assert not _upward(language, graph), "imports that run up the stage order:\n" + "\n".join(_upward(language, graph))


def test_each_stage_has_one_folder_on_each_side_under_its_name():
    for stage in STAGES:
        assert (ROOT / "src" / stage / "mod.rs").is_file(), f"src/{stage}/"
        assert (ROOT / "python" / "rotchain" / stage / "__init__.py").is_file(), f"python/rotchain/{stage}/"
        assert (ROOT / "tests" / stage).is_dir(), f"tests/{stage}/"
    assert {p.name for p in (ROOT / "src" / "python").glob("*.rs")} >= {f"{s}.rs" for s in STAGES}


def test_the_stage_order_sees_an_upward_import():
    graph = {"rotchain.kinematics.chain": {"rotchain.planning.plans", "rotchain._checks"}, "rotchain.planning.plans": {"rotchain.kinematics.chain"}}
    assert _upward("python", graph) == ["rotchain.kinematics.chain -> rotchain.planning.plans"]
    assert _upward("rust", {"lumped::model": {"stability::dense"}, "python::chain": {"lumped::model"}}) == ["lumped::model -> stability::dense"]


def _rust_functions(path: pathlib.Path):
    lines = _code(path.read_text()).splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?fn\s+(\w+)", line)
        if not m:
            continue
        depth, opened = 0, False
        for j in range(i, len(lines)):
            depth += lines[j].count("{") - lines[j].count("}")
            opened |= "{" in lines[j]
            if opened and depth <= 0:
                yield m.group(1), j - i + 1
                break
            if not opened and lines[j].rstrip().endswith(";"):
                break


def _python_functions(path: pathlib.Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.end_lineno - node.lineno + 1


def test_functions_are_short_enough_to_read_at_once():
    sources = [*(ROOT / "src").rglob("*.rs"), *(ROOT / "python" / "rotchain").rglob("*.py"), *(ROOT / "benches").rglob("*.rs"), *(ROOT / "benches").rglob("*.py")]
    long = []
    for path in sources:
        found = _rust_functions(path) if path.suffix == ".rs" else _python_functions(path)
        long += [f"{path.relative_to(ROOT)}:{name} ({n} lines)" for name, n in found if n > LONGEST]
    assert not long, f"functions longer than {LONGEST} lines:\n" + "\n".join(sorted(long))


def test_the_checks_see_what_they_look_for(tmp_path):
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
    f = tmp_path / "x.rs"
    f.write_text("pub fn one() {\n    let a = { 1 };\n}\n// fn not_code() {\nfn two(x: u8) -> u8 {\n    x\n}\n")
    assert list(_rust_functions(f)) == [("one", 3), ("two", 3)]
    assert "lumped::equilibrium" in _rust_graph()["stability::sweep"] and "stability::sweep" not in _rust_graph()["lumped::equilibrium"]
    g = tmp_path / "g.py"
    g.write_text("def long():\n" + "    x = 1\n" * (LONGEST + 1) + "\ndef short():\n    return 1\n")
    assert list(_python_functions(g)) == [("long", LONGEST + 2), ("short", 2)]


def test_the_python_graph_resolves_relative_imports_of_every_level(tmp_path):
    pkg = tmp_path / "pkg"
    for name, text in {
        "__init__.py": "from .top import a\n",
        "top.py": "from .sub import low\n",
        "sub/__init__.py": "",
        "sub/low.py": "from ..sub.mid import b\n",
        "sub/mid.py": "from .. import top\nimport pkg.sub\n",
        "other/far.py": "from ...outside import c\nfrom ..sub import low, mid\nfrom .. import sub\n",
    }.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(text)
    graph = _python_graph(pkg)
    assert graph["pkg"] == {"pkg.top"} and graph["pkg.other.far"] == {"pkg.sub.low", "pkg.sub.mid", "pkg.sub"}
    assert graph["pkg.sub.low"] == {"pkg.sub.mid"} and graph["pkg.sub.mid"] == {"pkg.top", "pkg.sub"}
    assert _cycle(graph) == ["pkg.top", "pkg.sub.low", "pkg.sub.mid", "pkg.top"]
