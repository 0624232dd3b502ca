"""The dependency rule of DESIGN.md, checked on the source with `ast`.

protocol imports no other package of ours; player and sim import only protocol (the composition root
player/__main__.py may also import sim); nothing but station imports station. No pickle anywhere. No import circle:
our modules' module-level imports (those under `if TYPE_CHECKING:` too) form no loop.
Ground truth stays out of the robot: under player/ only the composition root names it (the body's `ground_truth`,
the `GroundTruth` message, the string "ground_truth").
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

from protocol.messages import GroundTruth

ROOT = Path(__file__).resolve().parent.parent
OURS = ("protocol", "player", "sim", "station")
#: package -> the packages of ours it may import besides itself
ALLOWED = {"protocol": set(), "player": {"protocol"}, "sim": {"protocol"}, "station": {"protocol", "player", "sim"}}
COMPOSITION_ROOT = "player/__main__.py"
#: serialisers that unpickle, i.e. run code chosen by whoever wrote the bytes
PICKLERS = {"pickle", "_pickle", "cPickle", "cloudpickle", "dill", "shelve", "joblib"}


def imported_from(node: ast.ImportFrom, path: str) -> str:
    """The absolute dotted name of the module a `from ... import` statement in the file at `path` reads from."""
    if not node.level:
        return node.module or ""
    package = Path(path).parts[:-1]  # relative imports start at the file's package (for __init__.py too)
    base = ".".join(package[: len(package) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


def imported_modules(source: str, path: str) -> Iterator[tuple[int, str]]:
    """(line, absolute dotted name) of every module `source` imports, including importlib/__import__ calls
    with a literal name; relative imports are resolved against `path` (relative to the repository root).
    A relative import cannot leave its top-level package, so only absolute ones can break the rule."""
    for node in ast.walk(ast.parse(source, filename=path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            yield node.lineno, imported_from(node, path)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
            if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                yield node.lineno, node.args[0].value


def violations(source: str, path: str) -> list[str]:
    """What `source` (the file at `path`, relative to the root) imports against the rule."""
    owner = Path(path).parts[0]
    allowed = ALLOWED[owner] | {owner} | ({"sim"} if path == COMPOSITION_ROOT else set())
    found = []
    for line, module in imported_modules(source, path):
        top = module.split(".")[0]
        if top in OURS and top not in allowed:
            found.append(f"{path}:{line}: {owner} imports {module}")
        if top in PICKLERS:
            found.append(f"{path}:{line}: imports {module} (no pickle anywhere: DESIGN.md, Wire and files)")
    return found


def our_sources() -> list[Path]:
    return sorted(p for package in OURS for p in (ROOT / package).rglob("*.py"))


def test_the_rule_holds() -> None:
    sources = our_sources()
    assert any(p.parts[-2:] == ("protocol", "codec.py") for p in sources)  # we are looking in the right place
    problems = [v for p in sources for v in violations(p.read_text("utf-8"), p.relative_to(ROOT).as_posix())]
    assert not problems, "dependency rule broken:\n" + "\n".join(problems)


@pytest.mark.parametrize(
    "path, source",
    [
        ("protocol/codec.py", "import player.core"),
        ("protocol/codec.py", "from sim import world"),
        ("player/core.py", "from sim.body import SimBody"),
        ("player/core.py", "import station"),
        ("player/__main__.py", "from station.link import PlayerLink"),
        ("player/core.py", "def f():\n    import sim.body\n"),
        ("player/core.py", "import importlib\nimportlib.import_module('sim.body')"),
        ("player/core.py", "__import__('station')"),
        ("player/core.py", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from sim.body import SimBody\n"),
        ("sim/world.py", "from player.body import Body"),
        ("sim/world.py", "import station.app as app"),
        ("station/app.py", "import pickle"),
        ("sim/world.py", "from pickle import loads"),
        ("protocol/codec.py", "import cloudpickle"),
    ],
)
def test_the_checker_sees_violations(path: str, source: str) -> None:
    assert violations(source, path)


@pytest.mark.parametrize(
    "path, source",
    [
        ("protocol/codec.py", "from protocol.errors import ProtocolError\nimport numpy, msgpack"),
        ("protocol/codec.py", "from .errors import ProtocolError\nfrom . import schema"),
        ("player/vision/colour.py", "from ..body import Body\nfrom protocol import messages"),
        ("player/vision/__init__.py", "from . import colour\nfrom .colour import Table"),
        ("player/__main__.py", "from sim.body import SimBody"),
        ("sim/world.py", "import pybullet\nfrom protocol.robot import JOINTS"),
        ("station/app.py", "from player.core import Core\nfrom sim.world import World\nimport station.ui"),
        ("player/core.py", "import simulation, stationery, players"),  # prefixes are not packages
    ],
)
def test_the_checker_allows_what_the_rule_allows(path: str, source: str) -> None:
    assert violations(source, path) == []


def test_relative_imports_resolve_to_absolute_names() -> None:
    source = "from ..body import Body\nfrom . import regions\nfrom .lines import Line\nimport numpy as np"
    got = [name for _, name in imported_modules(source, "player/vision/colour.py")]
    assert got == ["player.body", "player.vision", "player.vision.lines", "numpy"]
    assert [name for _, name in imported_modules("from . import schema", "protocol/__init__.py")] == ["protocol"]


# --- import circles ------------------------------------------------------------------------------------------------

#: module -> {module of ours it imports when it is imported: where (path:line)}
ImportGraph = dict[str, dict[str, str]]


def module_name(path: str) -> str:
    """The dotted name of the module in the file at `path` (relative to the root); a package for its __init__.py."""
    parts = Path(path).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_level_imports(source: str, path: str, modules: set[str]) -> Iterator[tuple[int, str]]:
    """(line, name) of each of `modules` the file at `path` imports when it is imported: statements at module level,
    in if/try/with blocks (`if TYPE_CHECKING:` too: a type checker follows that circle) and in class bodies, not in
    functions (they import when called). `from package import name` imports the submodule package.name if there is
    one, else the package; importing a submodule also runs its package's __init__, which is not counted (an
    __init__ that gathers its submodules would make every sibling import a circle)."""
    stack: list[ast.AST] = [ast.parse(source, filename=path)]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = imported_from(node, path)
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        else:
            stack.extend(ast.iter_child_nodes(node))
            continue
        yield from ((node.lineno, name) for name in names if name in modules)


def import_graph(sources: dict[str, str]) -> ImportGraph:
    """The module-level imports among `sources` (path relative to the root -> source), without self-imports."""
    modules = {module_name(path): path for path in sources}
    graph: ImportGraph = {name: {} for name in modules}
    for name, path in modules.items():
        for line, target in module_level_imports(sources[path], path, set(modules)):
            if target != name:
                graph[name].setdefault(target, f"{path}:{line}")
    return graph


def circles(graph: ImportGraph) -> list[list[str]]:
    """The import circles, each as the path of imports from a module back to itself, e.g. [a, b, a]: in each group
    of modules that import each other (a strongly connected component of more than one module), the shortest circle
    through its first module (by name), then through the first module no circle named yet, until each is named."""
    order: dict[str, int] = {}  # Tarjan's algorithm: the order in which the depth-first search reached a module
    low: dict[str, int] = {}
    stack: list[str] = []
    groups: list[set[str]] = []

    def visit(module: str) -> None:
        order[module] = low[module] = len(order)
        stack.append(module)
        for target in graph[module]:
            if target not in order:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in stack:
                low[module] = min(low[module], order[target])
        if low[module] == order[module]:  # module is the first of its group reached: the group is on the stack above it
            group = set(stack[stack.index(module) :])
            del stack[stack.index(module) :]
            if len(group) > 1:
                groups.append(group)

    for module in sorted(graph):
        if module not in order:
            visit(module)
    found = []
    for group in groups:
        named: set[str] = set()
        for start in sorted(group):
            if start not in named:
                found.append(_shortest_circle(graph, group, start))
                named.update(found[-1])
    return sorted(found)


def _shortest_circle(graph: ImportGraph, group: set[str], start: str) -> list[str]:
    """The shortest path of imports within `group` from `start` back to it (breadth first)."""
    came_from: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for module in frontier:
            for target in sorted(set(graph[module]) & group):
                if target == start:
                    path = [module]
                    while path[-1] != start:
                        path.append(came_from[path[-1]])
                    return [*reversed(path), start]
                if target not in came_from:
                    came_from[target] = module
                    following.append(target)
        frontier = following
    raise AssertionError(f"no circle through {start}")  # a strongly connected group always has one


def describe(graph: ImportGraph, circle: list[str]) -> str:
    """'a -> b -> a  (a.py:3 imports b; b.py:7 imports a)'."""
    steps = "; ".join(f"{graph[a][b]} imports {b}" for a, b in zip(circle, circle[1:]))
    return f"{' -> '.join(circle)}  ({steps})"


def test_no_module_imports_itself_in_a_circle() -> None:
    """Module-level imports of ours form no circle: a circle makes the import order matter and the modules one."""
    graph = import_graph({p.relative_to(ROOT).as_posix(): p.read_text("utf-8") for p in our_sources()})
    assert "protocol.codec" in graph and graph["player.core"]  # we are looking at our modules and their imports
    found = circles(graph)
    assert not found, "import circles:\n" + "\n".join(describe(graph, circle) for circle in found)


def test_the_circle_checker_sees_circles_through_type_checking_and_classes_but_not_functions() -> None:
    sources = {
        "sim/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from sim.b import B\n",
        "sim/b.py": "class B:\n    from sim import c\n",
        "sim/c.py": "from . import a\n",
        "sim/d.py": "def f():\n    import sim.e\n",
        "sim/e.py": "import sim.d\nimport numpy\n",
        "sim/__init__.py": "from sim.a import *\n",
    }
    graph = import_graph(sources)
    assert graph["sim.c"] == {"sim.a": "sim/c.py:1"} and graph["sim.d"] == {}
    assert graph["sim.e"] == {"sim.d": "sim/e.py:1"} and graph["sim"] == {"sim.a": "sim/__init__.py:1"}
    assert circles(graph) == [["sim.a", "sim.b", "sim.c", "sim.a"]]
    assert describe(graph, ["sim.a", "sim.b", "sim.c", "sim.a"]) == (
        "sim.a -> sim.b -> sim.c -> sim.a  "
        "(sim/a.py:3 imports sim.b; sim/b.py:2 imports sim.c; sim/c.py:1 imports sim.a)"
    )


def test_the_circle_checker_names_a_shortest_circle_through_each_module_in_one() -> None:
    graph: ImportGraph = {
        "p.a": {"p.b": "p/a.py:1", "p.c": "p/a.py:2"},
        "p.b": {"p.a": "p/b.py:1"},
        "p.c": {"p.d": "p/c.py:1"},
        "p.d": {"p.a": "p/d.py:1"},
        "q.x": {"q.y": "q/x.py:1"},
        "q.y": {"q.x": "q/y.py:1", "p.a": "q/y.py:2"},
        "r.z": {"p.a": "r/z.py:1"},
    }
    assert circles(graph) == [["p.a", "p.b", "p.a"], ["p.c", "p.d", "p.a", "p.c"], ["q.x", "q.y", "q.x"]]
    del graph["p.b"]["p.a"], graph["q.y"]["q.x"]
    assert circles(graph) == [["p.a", "p.c", "p.d", "p.a"]]
    del graph["p.d"]["p.a"]
    assert circles(graph) == []

#: What names the ground truth in the source: the body's method (and any helper, argument or attribute of that name),
#: and the message type.
TRUTH_NAMES = {"ground_truth", GroundTruth.__name__}


def truth_readers(source: str, path: str) -> list[str]:
    """Where `source` (at `path`) names the ground truth: an attribute, name, import, definition, argument or keyword
    `ground_truth` or `GroundTruth`, or the string "ground_truth" (getattr's, a stream's name)."""
    found = []
    for node in ast.walk(ast.parse(source, filename=path)):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Attribute) and node.attr in TRUTH_NAMES:
            found.append(f"{path}:{line}: reads {ast.unparse(node)}")
        elif isinstance(node, ast.Name) and node.id in TRUTH_NAMES:
            found.append(f"{path}:{line}: names {node.id}")
        elif isinstance(node, ast.alias) and TRUTH_NAMES & {node.name.split(".")[-1], node.asname}:
            found.append(f"{path}:{line}: imports {node.name}")
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.name in TRUTH_NAMES:
            found.append(f"{path}:{line}: defines {node.name}")
        elif isinstance(node, (ast.arg, ast.keyword)) and (node.arg or "") in TRUTH_NAMES:
            found.append(f"{path}:{line}: passes {node.arg}")
        elif isinstance(node, ast.Constant) and node.value in (GroundTruth.TYPE, *TRUTH_NAMES):
            found.append(f"{path}:{line}: the string {node.value!r}")
    return found


def test_no_player_module_reads_the_ground_truth() -> None:
    """DESIGN.md: "Ground truth lives in the world, for the station, the referee and benchmarks; no player module
    reads it." Only the composition root hands it to the stations (its truth monitor); not even the Body interface
    names it."""
    sources = [p for p in our_sources() if p.relative_to(ROOT).parts[0] == "player"]
    assert any(p.relative_to(ROOT).as_posix() == COMPOSITION_ROOT for p in sources)
    readers = [
        r
        for p in sources
        if (path := p.relative_to(ROOT).as_posix()) != COMPOSITION_ROOT
        for r in truth_readers(p.read_text("utf-8"), path)
    ]
    assert not readers, "ground truth named inside the robot:\n" + "\n".join(readers)
    assert truth_readers((ROOT / COMPOSITION_ROOT).read_text("utf-8"), COMPOSITION_ROOT)  # the checker sees it there


@pytest.mark.parametrize(
    "source",
    [
        "truth = self.core.body.ground_truth()",
        "method = body.ground_truth",  # not called here, called later
        "read = getattr(body, 'ground_truth')",
        "ok = hasattr(self.body, 'ground_truth')",
        "from protocol.messages import GroundTruth",
        "from protocol import messages\nkind = messages.GroundTruth",
        "from protocol.messages import GroundTruth as Truth",
        "def f(ground_truth):\n    return ground_truth.robot",
        "f(ground_truth=None)",
        "def ground_truth(self):\n    return None",
        "wanted = dock.wants('ground_truth')",
    ],
)
def test_the_truth_checker_sees_every_way_of_naming_the_truth(source: str) -> None:
    assert truth_readers(source, "player/x.py")


def test_the_truth_checker_lets_other_truths_pass() -> None:
    source = '"""Never the simulator\'s truth."""\ntruth_table = {"truth": 1}\nframe = body.read()\nx = pose.x'
    assert truth_readers(source, "player/x.py") == []


def reached(graph: ImportGraph, start: str) -> set[str]:
    """Every module `start` imports when it is imported, directly or through others."""
    seen, frontier = set(), [start]
    while frontier:
        for target in graph[frontier.pop()]:
            if target not in seen:
                seen.add(target)
                frontier.append(target)
    return seen


def test_the_planner_never_reaches_the_radio() -> None:
    """player/planner/ (the roles, the auction, the team's view of player/planner/team_view.py) imports nothing that
    opens a socket: neither player.communication nor player.team, which drives it, directly or through another."""
    graph = import_graph({p.relative_to(ROOT).as_posix(): p.read_text("utf-8") for p in our_sources()})
    radio = {"player.communication", "player.team"}
    assert radio <= reached(graph, "player.core")  # the Core does reach them: the check can see it
    found = {m: sorted(reached(graph, m) & radio) for m in graph if m.startswith("player.planner")}
    assert "player.planner.roles.auction" in found
    assert not any(found.values()), {m: r for m, r in found.items() if r}
