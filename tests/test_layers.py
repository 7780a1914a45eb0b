"""The package's shape: imports go downwards only (results and stats, then theory, dem,
pipeline, cli), the module graph has no circle (imports inside functions included), and
no module imports another's private names."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "analysis" / "tapcell"
LAYERS = {"results": 0, "stats": 0, "errors": 0, "files": 0, "theory": 1, "dem": 2, "pipeline": 3, "cli": 4}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports() -> dict:
    """module -> {(imported module, names)} over every import in it."""
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        name = module_name(path)
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                base = package[:len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
                for alias in node.names:
                    # `from . import x` / `from .pkg import module` name a module
                    sub = f"{target}.{alias.name}" if target else alias.name
                    is_module = (PACKAGE / (sub.replace(".", "/") + ".py")).exists()
                    found.add((sub if is_module else target, None if is_module else alias.name))
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("tapcell"):
                found.add((node.module[len("tapcell."):], None))
        graph[name] = found
    return graph


def layer(module: str) -> int:
    return LAYERS.get(module.split(".")[0], 0) if module else 0


def test_imports_go_downwards():
    upward = [(m, t) for m, targets in imports().items() for t, _ in targets
              if m and layer(t) > layer(m)]
    assert upward == []


def test_no_circle():
    graph = {m: {t for t, _ in targets if t} for m, targets in imports().items()}
    done, path = set(), []

    def visit(m):
        if m in path:
            raise AssertionError("import circle: " + " -> ".join(path[path.index(m):] + [m]))
        if m in done:
            return
        path.append(m)
        for t in graph.get(m, ()):
            visit(t)
        path.pop()
        done.add(m)

    for m in graph:
        visit(m)


def test_no_private_names_across_modules():
    private = [(m, t, n) for m, targets in imports().items() for t, n in targets
               if n and n.startswith("_") and t != m]
    assert private == []


def test_the_command_line_does_not_load_mdanalysis():
    """`tapcell` starts without MDAnalysis (0.4 s of every call) and numba (0.2 s);
    they come with the commands that use them (classify, mc), and
    tapcell.ConfigGroupAnalysis still works."""
    import subprocess
    import sys
    code = ("import sys, tapcell.cli; "
            "late = {'MDAnalysis', 'numba'} & set(sys.modules); "
            "assert not late, late; "
            "import tapcell; tapcell.ConfigGroupAnalysis; assert 'MDAnalysis' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# The C++ build's floors (CMakeLists.txt): each folder includes only from its own floor
# or the ones below; the two styles do not include each other.
CPP_FLOORS = {"liggghts_src": 0, "fix_tap": 1, "compute_config": 1, "lmp_driver": 2}


def cpp_includes() -> list:
    """(including file, its folder, included project header's folder) of every
    #include "..." of a project header in the C++ sources."""
    repo = PACKAGE.parents[1]
    home = {p.name: p.parent.name for d in CPP_FLOORS for p in (repo / d).glob("*.h")}
    found = []
    for folder in CPP_FLOORS:
        for path in sorted((repo / folder).glob("*.[ch]*")):
            for line in path.read_text().splitlines():
                words = line.split()
                if len(words) >= 2 and words[0] == "#include" and words[1].startswith('"'):
                    header = words[1].strip('"')
                    if header in home:
                        found.append((path.name, folder, home[header]))
    return found


def test_cpp_includes_go_downwards_only():
    includes = cpp_includes()
    assert len(includes) > 20                 # the scan sees the project's includes
    upward = [(f, a, b) for f, a, b in includes
              if CPP_FLOORS[b] > CPP_FLOORS[a] or (CPP_FLOORS[b] == CPP_FLOORS[a] and a != b)]
    assert upward == []
    assert ("tapcell_styles.cpp", "lmp_driver", "fix_tap") in includes
