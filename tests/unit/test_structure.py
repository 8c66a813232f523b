"""The package's shape: no import cycle, no import inside a function to dodge one,
every name imported from the module that defines it."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "drake_mmimit"
SOURCES = sorted(PACKAGE.rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in SOURCES}


def _imports(tree: ast.AST) -> list[tuple[ast.stmt, str, list[str]]]:
    """(node, module, names) of every import of this package in ``tree``."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("drake_mmimit"):
            found.append((node, node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("drake_mmimit"):
                    found.append((node, alias.name, []))
    return found


def _graph() -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        deps = set()
        for _, module, names in _imports(ast.parse(path.read_text())):
            for n in names:  # "from drake_mmimit import icub_constants" imports a module
                if f"{module}.{n}" in MODULES:
                    deps.add(f"{module}.{n}")
            if module in MODULES:
                deps.add(module)
        graph[name] = deps - {name}
    return graph


def test_the_import_graph_of_the_package_has_no_cycle():
    graph = _graph()
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, stack: list[str]) -> bool:
        state[node] = 1
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                cycle.extend(stack[stack.index(dep) :] + [node, dep] if dep in stack else [node, dep])
                return True
            if dep not in state and visit(dep, stack + [node]):
                return True
        state[node] = 2
        return False

    for module in sorted(graph):
        if module not in state:
            assert not visit(module, []), f"import cycle: {' -> '.join(cycle)}"
    # The layering the design fixes: plumbing and the pure cores import nothing above them.
    assert graph["drake_mmimit.plumbing"] == set()
    assert graph["drake_mmimit.errors"] == set()
    assert "drake_mmimit.station" not in graph["drake_mmimit.scenario"]
    # What the scenario needs of the teacher (its path, timing and speeds) is below it, in teacher.py.
    assert not any(d.startswith("drake_mmimit.imitation") for d in graph["drake_mmimit.scenario"])
    assert not any(
        d.startswith("drake_mmimit.experiments")
        for m, ds in graph.items()
        for d in ds
        if "experiments" not in m and m != "drake_mmimit.cli"
    )


# The layers, bottom first (docs/models.md, "Layout"); a module imports only from its own layer or
# those below it. Every module must be placed here: a new one is placed on purpose.
LAYERS = {
    "bottom": ["errors", "plumbing", "seeding", "naming"],
    "pure cores and data": [
        "bounds",
        "music",
        "icub_constants",
        "kinematics",
        "layout",
        "melody",
        "teacher",
        "geometry",
        "io",
        "npz",
        "score",
        "settings",
        "model_writer",
        "perception.optical_flow",
        "perception.marker",
        "perception.noise",
        "perception.touch",
        "exploration.primitives",
        "exploration.dataset",
        "imitation.neighbours",
        "imitation.search",
        "imitation.press",
        "imitation.state_inference",
        "imitation.timing",
        "imitation.servo",
        "imitation.demonstration",
    ],
    "scenario": ["scenario"],
    "systems": [
        "arm",
        "keyboard",
        "station",
        "senses",
        "logs",
        "viz",
        "scripted",
        "perception.hand_tracking",
        "perception.tactile",
        "perception.proprioception",
        "exploration.babbling",
        "exploration.recorder",
        "imitation.controller",
        "imitation.servo_controller",
        "imitation.inference",
        "imitation.diffik",
    ],
    "wiring": ["exploration.wiring", "imitation.wiring"],
    "pipelines (run once)": ["pipelines.*"],
    "experiments (the paper's tables)": ["experiments.*"],
    "command": ["cli"],
}


def _layer(module: str) -> int:
    short = module.removeprefix("drake_mmimit").removeprefix(".")
    if short in ("", "perception", "exploration", "imitation", "pipelines", "experiments"):
        return 0  # a package's __init__ imports nothing
    for rank, names in enumerate(LAYERS.values()):
        for name in names:
            if short == name or (name.endswith(".*") and short.startswith(name[:-1])):
                return rank
    raise AssertionError(f"{module} is in no layer of LAYERS: place it")


def test_every_module_is_placed_in_one_layer_and_every_placed_name_is_a_module():
    # A package whose modules span layers (perception/, exploration/, imitation/) is placed module by
    # module; only the pipelines and the experiments, one layer each, are placed as a whole.
    placed = [name for names in LAYERS.values() for name in names]
    assert len(placed) == len(set(placed))
    short = {m.removeprefix("drake_mmimit.") for m in MODULES if m != "drake_mmimit"}
    packages = {m for m in short if MODULES[f"drake_mmimit.{m}"].name == "__init__.py"}
    stale = [n for n in placed if not (n in short or (n.endswith(".*") and n[:-2] in packages))]
    assert not stale, f"placed but not a module: {stale}"
    assert [n for n in placed if n.endswith(".*")] == ["pipelines.*", "experiments.*"]
    for module in MODULES:
        _layer(module)  # raises for a module in no layer
    imitation = {m for m in short if m.startswith("imitation.")}
    assert imitation <= set(placed), f"imitation/ modules placed by no name: {sorted(imitation - set(placed))}"


def _declares_a_system(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    return any(
        isinstance(node, ast.ClassDef)
        and any(isinstance(b, (ast.Name, ast.Attribute)) and ast.unparse(b).endswith("LeafSystem") for b in node.bases)
        for node in ast.walk(tree)
    )


def _imports_pydrake_systems(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    return any(
        isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pydrake.systems")
        for node in ast.walk(tree)
    ) or any(
        isinstance(node, ast.Import) and any(a.name.startswith("pydrake.systems") for a in node.names)
        for node in ast.walk(tree)
    )


def test_every_module_below_the_scenario_is_pure_and_the_systems_are_above_it():
    """A module placed below the scenario makes no system (no LeafSystem, no pydrake.systems):
    imitation/'s pure cores and its data and files (the demonstration: the recorded references and
    their file) are there; a module declaring a LeafSystem is in the systems layer or above."""
    scenario = list(LAYERS).index("scenario")
    systems = list(LAYERS).index("systems")
    wrong = []
    for name, path in MODULES.items():
        rank = _layer(name)
        if rank < scenario and (_declares_a_system(path) or _imports_pydrake_systems(path)):
            wrong.append(f"{name} ({list(LAYERS)[rank]}) makes a system")
        if _declares_a_system(path) and rank < systems:
            wrong.append(f"{name} ({list(LAYERS)[rank]}) declares a LeafSystem below the systems layer")
    assert not wrong
    assert _layer("drake_mmimit.imitation.demonstration") < scenario
    assert _layer("drake_mmimit.imitation.wiring") == list(LAYERS).index("wiring")


def test_every_module_imports_only_from_its_layer_or_below():
    wrong = [
        f"{m} ({list(LAYERS)[_layer(m)]}) imports {d} ({list(LAYERS)[_layer(d)]})"
        for m, deps in _graph().items()
        for d in sorted(deps)
        if _layer(d) > _layer(m)
    ]
    assert not wrong


def test_no_module_imports_the_package_inside_a_function():
    offenders = []
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                offenders += [f"{name}.{fn.name}: {module}" for _, module, _ in _imports(fn)]
    assert not offenders


def _defined_names(path: Path) -> set[str]:
    """Names a module defines itself (not the ones it imports)."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


@pytest.mark.parametrize("tree", ["drake_mmimit", "tests", "benchmarks"])
def test_every_name_is_imported_from_the_module_that_defines_it(tree):
    wrong = []
    for path in sorted((ROOT / tree).rglob("*.py")):
        for _, module, names in _imports(ast.parse(path.read_text())):
            if module not in MODULES:
                continue
            defined = _defined_names(MODULES[module])
            for n in names:
                if f"{module}.{n}" in MODULES:
                    continue  # a submodule
                if n not in defined:
                    wrong.append(f"{path.relative_to(ROOT)}: {n} from {module}")
    assert not wrong


def test_every_module_imports_alone_in_a_fresh_interpreter():
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\nprint('ok')"
    done = subprocess.run(
        [sys.executable, "-c", code, *sorted(MODULES)], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
