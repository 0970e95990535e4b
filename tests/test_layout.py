"""The package layout follows the data flow: imports point one way, with no cycle, and the README's
layout lists every folder and module that exists."""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "oddit"
# rooms in data-flow order: a module may import its own room and the rooms before it, never after
ORDER = ["__init__", "errors", "validate", "vessels", "cards", "resample", "inject", "sim", "twin", "detect", "eval", "logs", "app", "cli", "__main__"]


def _module(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module this file imports, top level or inside functions, as absolute names."""
    mod = _module(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.add(target)
            out |= {f"{target}.{a.name}" for a in node.names}      # `from . import metrics`
    return out


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _graph() -> dict[str, set[str]]:
    files = {_module(p): p for p in PKG.rglob("*.py")}
    return {m: {i for i in _imports(p) if i in files and i != m} for m, p in files.items()}


def test_imports_point_down_the_data_flow():
    bad = [(m, i) for m, deps in _graph().items() for i in deps
           if ORDER.index(_room(i)) > ORDER.index(_room(m))]
    assert not bad, f"imports running back up the data flow: {bad}"


def test_no_import_cycle():
    graph, state, cycle = _graph(), {}, []

    def visit(m, stack):
        state[m] = "open"
        for d in sorted(graph[m]):
            if state.get(d) == "open":
                cycle.append(stack[stack.index(d):] + [d] if d in stack else [m, d])
            elif d not in state:
                visit(d, stack + [d])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    # a package importing its own submodules in __init__ is not a cycle of rooms; a module importing
    # its package's __init__ that imports it back would be
    assert not cycle, f"import cycles: {cycle}"


def test_library_never_imports_streamlit_or_pages():
    for p in PKG.rglob("*.py"):
        bad = {i for i in _imports(p) if i.split(".")[0] in ("streamlit", "views", "appkit", "app")}
        assert not bad, f"{p.relative_to(ROOT)} imports {bad}"


def test_readme_layout_matches_the_tree():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Layout\n.*?```\n(.*?)```", readme, re.S).group(1)
    folders = sorted(p for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists())
    modules = [f for d in folders for f in sorted(d.glob("*.py")) if not f.name.startswith("_")]
    top = [f for f in sorted(PKG.glob("*.py")) if not f.name.startswith("_")]
    assert len(folders) == 7 and len(modules) > 40 and top            # the checks below are not vacuous
    for d in folders:
        assert f"oddit/{d.name}/" in block, f"README layout lacks oddit/{d.name}/"
    for f in modules:
        assert re.search(rf"\b{re.escape(f.stem)}\.py", block), f"README layout lacks {f.parent.name}/{f.name}"
    for f in top:
        assert f"oddit/{f.name}" in block, f"README layout lacks oddit/{f.name}"
    named = set(re.findall(r"oddit/(\w+)/", block))
    assert named <= {p.name for p in PKG.iterdir() if p.is_dir()}, f"README names folders that do not exist: {named}"


def test_pages_hold_no_vessel_facts():
    """Vessel names, feature lists and disturbance magnitudes come from the library, not from the pages
    (views/ and the Live twin's parts in livepage/)."""
    from oddit.vessels import VESSELS

    pages = sorted((ROOT / "views").glob("*.py")) + sorted((ROOT / "livepage").glob("*.py"))
    assert len(pages) >= 10
    for page in pages:
        tree = ast.parse(page.read_text())
        defaults = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Assign)
                    and any(isinstance(t, ast.Name) and t.id == "DEFAULT_VESSEL" for t in n.targets)}
        names = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value in VESSELS
                 and id(n) not in defaults]
        assert not names, f"{page.name} names vessels {names}; ask oddit.vessels"
        for node in ast.walk(tree):
            if isinstance(node, (ast.List, ast.Tuple)) and len(node.elts) >= 3:
                items = [e.value for e in node.elts if isinstance(e, ast.Constant)]
                states = set().union(*(v.feature_states for v in VESSELS.values()))
                assert not (len(items) == len(node.elts) and set(items) <= states), \
                    f"{page.name} lists features {items}; use the vessel's declarations"


def test_detection_is_torch_free():
    """``oddit.detect`` scores on the twin's public frames in NumPy: importing all of it loads no torch."""
    import subprocess
    import sys

    mods = sorted(_module(p) for p in (PKG / "detect").glob("*.py"))
    code = "import sys\n" + "".join(f"import {m}\n" for m in mods) + "print('torch' in sys.modules)"
    got = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert len(mods) >= 9 and got.stdout.strip() == "False"


def test_detectors_read_no_private_of_the_twin():
    """Detection reads the twin's public API only (forecasts, step_errors, row_errors, check, ...)."""
    for p in (PKG / "detect").glob("*.py"):
        found = re.findall(r"twin\._\w+", p.read_text())
        assert not found, f"{p.name} reaches into the twin: {found}"
