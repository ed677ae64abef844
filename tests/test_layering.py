"""The tree shows the architecture: no import cycle among the project's modules, and the
layers import only downward (the env knows no learner, learners know neither pybullet nor
Ray, the pool knows nothing of fuzzy logic). Imports inside functions count too."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"biped_marl": ROOT / "biped_marl", "biped_marl.agents": ROOT / "agents",
            "biped_marl.workers": ROOT / "workers"}


def modules() -> dict[str, Path]:
    out = {}
    for package, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            parts = path.relative_to(folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join((package, *parts))] = path
    return out


def imports(name: str, path: Path) -> set[str]:
    """Every module ``name`` imports, at any level of its code (absolute names)."""
    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.rsplit(".", 1)[0]
            target = (f"{base}.{node.module}" if node.module else base) if node.level \
                else node.module
            found.add(target)
            found.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


def graph() -> dict[str, set[str]]:
    mods = modules()
    return {m: {t for t in imports(m, p) if t in mods and t != m} for m, p in mods.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    assert cycles(graph()) == []


def test_the_cycle_finder_finds_one():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_layers_import_only_downward():
    mods = modules()
    for name, path in mods.items():
        found = imports(name, path)
        if name.startswith("biped_marl.agents"):
            assert not {"pybullet", "ray"} & found, f"{name} imports pybullet or ray"
            assert not any(t.startswith("biped_marl.workers") for t in found), name
        elif name.startswith("biped_marl.workers"):
            continue
        else:  # the env's package
            assert not any(t.startswith(("biped_marl.agents", "biped_marl.workers"))
                           for t in found), f"{name} imports a learner or a worker"
    pool = imports("biped_marl.workers.pool.ray_pool", mods["biped_marl.workers.pool.ray_pool"])
    assert not any("fuzzy" in t or t.endswith((".asn", ".critics")) for t in pool)


WORKER_LAYERS = ("pool", "evaluation", "training", "reporting", "cli")
"""The roles of ``workers/``, bottom first: each imports only from the roles below it (and
from itself): the pool runtime, evaluation, training, reporting, the command lines."""


def worker_layer(module: str) -> int | None:
    """The index in WORKER_LAYERS of a ``biped_marl.workers`` module, None outside them."""
    parts = module.split(".")
    if parts[:2] != ["biped_marl", "workers"] or len(parts) < 3:
        return None
    return WORKER_LAYERS.index(parts[2])


def test_every_worker_module_sits_in_a_role():
    names = [m for m in modules() if m.startswith("biped_marl.workers.")]
    assert names and all(worker_layer(m) is not None for m in names), names


def test_worker_roles_import_only_downward():
    for name, targets in graph().items():
        mine = worker_layer(name)
        if mine is None:
            continue
        upward = sorted(t for t in targets if (worker_layer(t) or 0) > mine)
        assert not upward, f"{name} ({WORKER_LAYERS[mine]}) imports from above: {upward}"


def test_the_layer_check_sees_an_upward_import():
    assert worker_layer("biped_marl.workers.reporting.quick") > worker_layer(
        "biped_marl.workers.pool.ray_pool")
    assert worker_layer("biped_marl.agents.ga") is None
