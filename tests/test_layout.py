"""The package's shape: four wings importing only downwards, no import cycles, lessons in their
fixed files using public names only. Read from the source with ast, imports inside functions
included (a lazy import is a dependency too)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = REPO / "playground"
WINGS = ("engine", "optics", "checking", "grading")
# what each wing may import of the package, besides itself
ALLOWED = {"optics": set(), "engine": {"optics"}, "checking": {"engine", "optics"},
           "grading": {"checking", "engine", "optics"}, "top": set(WINGS)}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, name: str) -> set[str]:
    """Every playground module ``path`` imports (a ``from X import y`` counts X, and X.y where
    that is a module)."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            found.add(mod)
            found |= {f"{mod}.{a.name}" for a in node.names}
    return {m for m in found if m == "playground" or m.startswith("playground.")}


def graph() -> dict[str, set[str]]:
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: {m for m in imports(p, name) if m in files and m != name}
            for name, p in files.items()}


def wing(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 and parts[1] in WINGS else \
        (parts[1] if len(parts) == 2 and parts[1] in WINGS else "top")


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_every_module_is_in_a_wing_or_at_the_top():
    top = {"playground", "playground.cli", "playground.bench", "playground.shadercost",
           "playground.watch", "playground.api", "playground.slides", "playground.__main__"}
    for name in graph():
        assert wing(name) != "top" or name in top, f"{name} belongs in one of the wings"


def test_wings_import_only_downwards():
    bad = [f"{a} imports {b}" for a, deps in graph().items() for b in deps
           if wing(b) != wing(a) and wing(b) not in ALLOWED[wing(a)]
           and b != "playground"]
    assert not bad, "\n".join(bad)


def test_the_package_root_imports_nothing_eagerly():
    """Any wing may read ``playground.__version__``: the root imports no wing when it is
    imported (its optics re-exports load on first use)."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text())
    eager = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert not eager, [ast.unparse(n) for n in eager]


def test_no_import_cycles():
    assert cycles(graph()) == []


def test_optics_imports_no_gl():
    for p in (PACKAGE / "optics").glob("*.py"):
        tree = ast.parse(p.read_text())
        names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                 for a in n.names} | {n.module.split(".")[0] for n in ast.walk(tree)
                                      if isinstance(n, ast.ImportFrom) and n.module and not n.level}
        assert not names & {"moderngl", "OpenImageIO", "trimesh", "pyrender"}, p


LESSON_FILES = sorted(REPO.glob("lessons/*/*.py"))


@pytest.mark.parametrize("path", LESSON_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_lessons_use_public_names_only(path):
    private = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("playground"):
            private += [f"{node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
            private += [node.module] if any(p.startswith("_") for p in node.module.split(".")) else []
        elif isinstance(node, ast.Attribute) and node.attr.startswith("_") and \
                not node.attr.startswith("__"):
            base = node.value
            if isinstance(base, ast.Name) and base.id in _playground_names(path):
                private.append(f"{base.id}.{node.attr}")
    assert not private, f"{path}: private names of the playground used: {private}"


def _playground_names(path: Path) -> set[str]:
    """The local names a lesson file binds to playground modules."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("playground"):
            names |= {a.asname or a.name for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names
                      if a.name.startswith("playground")}
    return names


@pytest.mark.parametrize("lesson", sorted(p.parent for p in REPO.glob("lessons/*/lesson.toml")),
                         ids=lambda p: p.name)
def test_lessons_have_the_fixed_files(lesson):
    from playground.checking.lessons import ROLES
    for role in ("calls", "truth", "passes", "checks"):
        assert (lesson / f"{role}.py").is_file(), f"{lesson.name} has no {role}.py"
    extra = {p.stem for p in lesson.glob("*.py")} - set(ROLES)
    assert not extra, f"{lesson.name}: files without a fixed role: {extra}"
    # calls.py runs beside the student's code, loaded on its own: no truth, no sibling files
    tree = ast.parse((lesson / "calls.py").read_text())
    rel = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level]
    assert not rel, f"{lesson.name}/calls.py imports lesson files {rel}"


def test_optics_reexports_for_notebooks():
    import playground
    from playground import brdf, envmap
    from playground.optics import brdf as b2
    assert brdf is b2 and envmap.__name__ == "playground.optics.envmap"
    with pytest.raises(AttributeError):
        playground.no_such_module        # noqa: B018
