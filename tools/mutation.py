"""Mutation testing for the core modules: does the suite notice a small, deliberate bug?

For each listed module the tool enumerates mutants from the module's AST (an operator swapped,
a comparison's edge moved, a constant off by one, a clamp or round-half-up removed, a state
write deleted), applies each one to a temporary copy of the repo (never to the working tree)
and runs only that module's test files there (``MODULES``) with ``pytest -x`` at ``nice 15``.
A mutant is *killed* if a test fails, *survived* if all pass, *timeout* if the run exceeds its
limit.  Mutants listed in tools/mutation_equivalents.toml (equivalent: no test can tell them
apart, with the reason) are counted as *equivalent* and not run.

numba: the unmutated run fills a cache directory; each mutant gets a copy of it without the
kernels of the mutated module and of every module that imports it, directly or not (numba's
own cache only re-validates a kernel against its own file, see firmware_model/_jitcache.py,
so a kernel that inlined mutated code must go).  No bytecode cache; a fixed hypothesis seed.

Big modules run a seeded random sample of their mutants by default (``DEFAULT_SAMPLE``); the
table and the JSON say, per module, how many mutants it has, how many were run and how they
were chosen.  The score is killed / (killed + survived) over the mutants run; timeouts are
shown apart.

    python tools/mutation.py                      # every module, default samples, table
    python tools/mutation.py --module protocol/lanes.py --json
    python tools/mutation.py --module host/planner/bspline.py --sample 0      # all mutants
    python tools/mutation.py --module protocol/link.py --sample 30 --seed 7
    python tools/mutation.py --list --module firmware_model/luts.py
    python tools/mutation.py --module protocol/link.py --ids 3,17   # re-run chosen mutants

About 20-80 s per mutant on 2 shared cores (a firmware mutant recompiles the kernels that
depend on it); one run at a time.
"""

from __future__ import annotations

import argparse
import ast
import concurrent.futures
import dataclasses
import functools
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
EQUIVALENTS = Path(__file__).resolve().parent / "mutation_equivalents.toml"

#: Module -> its test files, fastest first (``-x`` stops at the first failure).
MODULES: dict[str, tuple[str, ...]] = {
    "protocol/lanes.py": (
        "tests/protocol/test_proto_lanes.py",
        "tests/protocol/test_proto_link.py",
    ),
    "protocol/framing.py": (
        "tests/protocol/test_proto_frame_edges.py",
        "tests/protocol/test_proto_golden_hex.py",
        "tests/protocol/test_proto_roundtrip.py",
        "tests/protocol/test_proto_fuzz.py",
        "tests/protocol/test_proto_golden_doc.py",
        "tests/protocol/test_proto_bit_errors.py",
    ),
    "protocol/link.py": (
        "tests/protocol/test_proto_lanes.py",
        "tests/protocol/test_proto_link.py",
        "tests/protocol/test_proto_fuzz.py",
        "tests/protocol/test_proto_soak.py",
    ),
    "firmware_model/fixedpoint.py": (
        "tests/firmware/test_fixedpoint_exhaustive.py",
        "tests/firmware/test_fixedpoint.py",
        "tests/firmware/test_luts.py",
        "tests/firmware/test_pid.py",
    ),
    "firmware_model/luts.py": (
        "tests/firmware/test_lut_rounding.py",
        "tests/firmware/test_luts.py",
    ),
    "firmware_model/ctrl_fixed.py": (
        "tests/firmware/test_ctrl_edges.py",
        "tests/firmware/test_pid.py",
        "tests/firmware/test_pid_clamp.py",
        "tests/firmware/test_latency.py",
        "tests/firmware/test_overflow.py",
        "tests/firmware/test_tracking.py",
        "tests/firmware/test_fixed_vs_float.py",
    ),
    "host/planner/bspline.py": (
        "tests/planner/test_bspline_edges.py",
        "tests/planner/test_bspline.py",
        "tests/planner/test_pipeline.py",
    ),
}

#: Helpers whose call can be replaced by one argument: name -> index of the passed-through
#: argument.  ``sat*``/``wrap*``/``_checked`` remove a clamp or a wrap; ``rshift_round`` is
#: handled apart (round half up -> floor).
#: Default per-module sample size (a seeded random sample, ``--seed``), for modules too big to
#: run in full in a session on 2 shared cores; the others run every mutant.  ``--sample 0``
#: runs all.  The score is over the mutants run, and the JSON says which were.
DEFAULT_SAMPLE: dict[str, int] = {
    "protocol/framing.py": 30,
    "protocol/link.py": 12,
    "firmware_model/ctrl_fixed.py": 12,
    "firmware_model/luts.py": 12,
    "firmware_model/fixedpoint.py": 20,
    "host/planner/bspline.py": 12,
}

#: Niceness of every pytest run (the machine is shared).
NICE = 15

PASSTHROUGH = {"sat_s": 0, "sat_sym": 0, "wrap_s": 0, "wrap_u": 0, "_checked": 1}

_BINOP_SWAP: dict[type[ast.operator], type[ast.operator]] = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Add,
    ast.FloorDiv: ast.Mult,
    ast.Div: ast.Mult,
    ast.Mod: ast.FloorDiv,
    ast.LShift: ast.RShift,
    ast.RShift: ast.LShift,
    ast.BitAnd: ast.BitOr,
    ast.BitOr: ast.BitAnd,
    ast.BitXor: ast.BitOr,
    ast.Pow: ast.Mult,
}
_CMP_SWAP: dict[type[ast.cmpop], type[ast.cmpop]] = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
    ast.In: ast.NotIn,
    ast.NotIn: ast.In,
}


@dataclasses.dataclass(frozen=True)
class Mutant:
    """One mutation site: where, which operator, the original and the mutated source."""

    module: str
    index: int
    line: int
    scope: str  # enclosing function/class, dotted
    operator: str
    original: str
    replacement: str
    span: tuple[int, int]  # byte offsets of the replaced text in the module source


def _line_offsets(data: bytes) -> list[int]:
    offsets = [0]
    for line in data.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    return offsets


def _is_docstring(node: ast.AST, parent: ast.AST | None) -> bool:
    return (
        isinstance(node, ast.Expr)
        and isinstance(node.value, ast.Constant)
        and isinstance(node.value.value, str)
    )


class _Finder(ast.NodeVisitor):
    """Collects (node, operator, mutated node or source) in a deterministic walk order."""

    def __init__(self) -> None:
        self.sites: list[tuple[ast.AST, str, str, str]] = []  # node, scope, operator, new src
        self.scope: list[str] = []

    def _add(self, node: ast.AST, operator: str, new: str) -> None:
        self.sites.append((node, ".".join(self.scope) or "<module>", operator, new))

    def _scoped(self, node: ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) -> None:
        self.scope.append(node.name)
        # Skip decorators, annotations and default-argument annotations: not behaviour.
        body = node.body
        for stmt in body:
            self.visit(stmt)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for default in node.args.defaults + [d for d in node.args.kw_defaults if d]:
                self.visit(default)
        self.scope.pop()

    visit_FunctionDef = _scoped
    visit_AsyncFunctionDef = _scoped
    visit_ClassDef = _scoped

    def visit_AnnAssign(self, node: ast.AnnAssign) -> None:
        if node.value is not None:
            self.visit(node.value)

    def visit_Import(self, node: ast.Import) -> None:
        return

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        return

    def visit_Expr(self, node: ast.Expr) -> None:
        if _is_docstring(node, None):
            return
        if isinstance(node.value, ast.Call) and self.scope:
            self._add(node, "delete-call", "pass")
        self.generic_visit(node)

    def visit_Assign(self, node: ast.Assign) -> None:
        if self.scope and all(isinstance(t, ast.Attribute | ast.Subscript) for t in node.targets):
            self._add(node, "delete-store", "pass")
        self.generic_visit(node)

    def visit_AugAssign(self, node: ast.AugAssign) -> None:
        swap = _BINOP_SWAP.get(type(node.op))
        if swap is not None:
            new = ast.AugAssign(target=node.target, op=swap(), value=node.value)
            self._add(node, "augassign", ast.unparse(new))
        if self.scope:
            self._add(node, "delete-store", "pass")
        self.generic_visit(node)

    def visit_BinOp(self, node: ast.BinOp) -> None:
        swap = _BINOP_SWAP.get(type(node.op))
        if swap is not None:
            new = ast.BinOp(left=node.left, op=swap(), right=node.right)
            self._add(node, "binop", f"({ast.unparse(new)})")
        self.generic_visit(node)

    def visit_Compare(self, node: ast.Compare) -> None:
        for k, op in enumerate(node.ops):
            swap = _CMP_SWAP.get(type(op))
            if swap is not None:
                ops = list(node.ops)
                ops[k] = swap()
                new = ast.Compare(left=node.left, ops=ops, comparators=node.comparators)
                self._add(node, "compare", f"({ast.unparse(new)})")
        if len(node.ops) == 1 and isinstance(node.ops[0], ast.Lt | ast.LtE | ast.Gt | ast.GtE):
            right = node.comparators[0]
            if not isinstance(right, ast.Constant):  # constants get "const" already
                bumped = ast.BinOp(left=right, op=ast.Add(), right=ast.Constant(1))
                new = ast.Compare(left=node.left, ops=node.ops, comparators=[bumped])
                self._add(node, "bound", f"({ast.unparse(new)})")
        self.generic_visit(node)

    def visit_BoolOp(self, node: ast.BoolOp) -> None:
        other = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        self._add(node, "boolop", f"({ast.unparse(ast.BoolOp(op=other, values=node.values))})")
        self.generic_visit(node)

    def visit_UnaryOp(self, node: ast.UnaryOp) -> None:
        if isinstance(node.op, ast.Not | ast.USub | ast.Invert):
            self._add(node, "unary", f"({ast.unparse(node.operand)})")
        self.generic_visit(node)

    def visit_Constant(self, node: ast.Constant) -> None:
        if isinstance(node.value, bool):
            self._add(node, "const", str(not node.value))
        elif isinstance(node.value, int):
            self._add(node, "const", str(node.value + 1))

    def visit_Call(self, node: ast.Call) -> None:
        name = node.func.id if isinstance(node.func, ast.Name) else None
        if name == "rshift_round" and len(node.args) == 2:
            x, n = (ast.unparse(a) for a in node.args)
            self._add(node, "round-floor", f"(({x}) >> ({n}))")
        elif name in PASSTHROUGH and len(node.args) > PASSTHROUGH[name]:
            self._add(node, "unclamp", f"({ast.unparse(node.args[PASSTHROUGH[name]])})")
        self.generic_visit(node)


def mutants(module: str) -> list[Mutant]:
    """Every mutant of ``module`` (a path relative to the repo), in a stable order."""
    data = (REPO / module).read_bytes()
    tree = ast.parse(data)
    offsets = _line_offsets(data)
    finder = _Finder()
    finder.visit(tree)
    out: list[Mutant] = []
    for node, scope, operator, new in finder.sites:
        start = offsets[node.lineno - 1] + node.col_offset  # type: ignore[attr-defined]
        end = offsets[node.end_lineno - 1] + node.end_col_offset  # type: ignore[attr-defined]
        original = data[start:end].decode()
        out.append(
            Mutant(module, len(out), node.lineno, scope, operator, original, new, (start, end))  # type: ignore[attr-defined]
        )
    return out


def apply(mutant: Mutant, data: bytes) -> bytes:
    """The module source with ``mutant`` applied."""
    start, end = mutant.span
    return data[:start] + mutant.replacement.encode() + data[end:]


def _squash(text: str) -> str:
    return " ".join(text.split())


def load_equivalents(path: Path = EQUIVALENTS) -> list[dict[str, str]]:
    """The table of equivalent mutants (module, scope, operator, original, replacement, reason)."""
    if not path.exists():
        return []
    with path.open("rb") as f:
        return list(tomllib.load(f).get("equivalent", []))


def equivalent_reason(mutant: Mutant, table: list[dict[str, str]]) -> str | None:
    """The table's reason if ``mutant`` is listed as equivalent (matched on scope and code, not
    on line numbers, so the table survives edits elsewhere in the module).  A row's optional
    ``context`` must then also occur in the mutant's source line (for a constant or comparison
    that occurs more than once in the same function)."""
    line = _squash(_source_line(mutant.module, mutant.line))
    for row in table:
        if (
            row["module"] == mutant.module
            and row["scope"] == mutant.scope
            and row["operator"] == mutant.operator
            and _squash(row["original"]) == _squash(mutant.original)
            and _squash(row["replacement"]) == _squash(mutant.replacement)
            and _squash(row.get("context", "")) in line
        ):
            return row["reason"]
    return None


@functools.cache
def _source_lines(module: str) -> list[str]:
    return (REPO / module).read_text().splitlines()


def _source_line(module: str, line: int) -> str:
    return _source_lines(module)[line - 1]


_IGNORE = shutil.ignore_patterns(
    ".git",
    ".venv",
    "__pycache__",
    ".hypothesis",
    ".pytest_cache",
    ".mypy_cache",
    ".ruff_cache",
    "*.egg-info",
    "build",
    "omnipen-out",
    "*.nbi",
    "*.nbc",
)


def _copy_repo(dest: Path) -> Path:
    root = dest / "repo"
    shutil.copytree(REPO, root, ignore=_IGNORE)
    return root


def _module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path, package: str) -> set[str]:
    """Modules ``path`` imports (absolute names; ``from pkg import mod`` counts as ``pkg.mod``)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
    return out


def dependents(module: str, root: Path = REPO) -> set[Path]:
    """Source files under ``root`` that import ``module`` directly or transitively, and the
    module itself: the files whose cached numba kernels may have inlined mutated code."""
    sources = [
        p for top in ("firmware_model", "host", "protocol") for p in (root / top).rglob("*.py")
    ]
    names = {_module_name(p, root): p for p in sources}
    graph = {}
    for name, path in names.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        graph[name] = {i for i in _imports(path, package) if i in names}
    target = _module_name(root / module, root)
    hit = {target}
    while True:
        more = {n for n, deps in graph.items() if n not in hit and deps & hit}
        if not more:
            return {names[n] for n in hit}
        hit |= more


def _warm_cache(base: Path, dest: Path, stale: set[Path]) -> None:
    """Copy the unmutated run's numba cache to ``dest`` without the kernels of ``stale`` files.

    numba's user cache directory holds ``<dir name>_<hash>/<file stem>.<function>-<line>...``;
    a kernel is dropped if its directory name and file stem match a stale source file (matching
    on names only can drop a few more than needed, never fewer)."""
    keys = {(p.parent.name, p.stem) for p in stale}
    shutil.copytree(base, dest, dirs_exist_ok=True) if base.exists() else dest.mkdir()
    for entry in dest.glob("*/*.nb[ic]"):
        if (entry.parent.name.rpartition("_")[0], entry.name.split(".")[0]) in keys:
            entry.unlink()


def _pytest(
    root: Path, tests: tuple[str, ...], timeout: float, cache: Path, keep: bool = False
) -> tuple[str, float]:
    """Run the tests in a fresh interpreter in the copy at ``root``, at ``nice 15``; (verdict,
    seconds).  ``cache`` is the numba cache directory, deleted afterwards unless ``keep``.

    (A fork of a preloaded parent was tried and gave wrong verdicts: some state leaked
    between consecutive mutants, so every run is a new process.)"""
    env = dict(os.environ)
    env.update(
        PYTHONPATH=str(root),
        PYTHONDONTWRITEBYTECODE="1",
        NUMBA_CACHE_DIR=str(cache),
        HYPOTHESIS_PROFILE="ci",
        HYPOTHESIS_SEED="0",
    )
    cmd = ["nice", "-n", str(NICE), sys.executable, "-m", "pytest", "-x", "-q",
           "-p", "no:cacheprovider", "-o", "addopts=", "--no-header", *tests]  # fmt: skip
    t0 = time.monotonic()
    log = os.environ.get("MUTATION_LOG")
    try:
        with open(log or os.devnull, "a") as out:
            proc = subprocess.run(
                cmd, cwd=root, env=env, timeout=timeout, stdout=out, stderr=out, check=False
            )
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - t0
    finally:
        if not keep:
            shutil.rmtree(cache, ignore_errors=True)
    elapsed = time.monotonic() - t0
    code = proc.returncode
    if code == 0:
        return "survived", elapsed
    if code in (1, 2, 3) or code < 0:  # failed / collection error / exception / signal (a
        return "killed", elapsed  # jitted kernel indexing out of bounds can segfault)
    raise RuntimeError(f"pytest exited {code} in {root}")


@dataclasses.dataclass
class ModuleResult:
    module: str
    baseline_s: float
    mutants: int = 0  # in the module
    selected: int = 0  # of which run or matched as equivalent
    selection: str = "all"
    killed: int = 0
    survived: int = 0
    timeout: int = 0
    equivalent: int = 0
    mutant_s: float = 0.0  # wall seconds spent running mutants
    survivors: list[dict[str, object]] = dataclasses.field(default_factory=list)
    timeouts: list[dict[str, object]] = dataclasses.field(default_factory=list)
    equivalents: list[dict[str, object]] = dataclasses.field(default_factory=list)

    @property
    def score(self) -> float | None:
        n = self.killed + self.survived
        return self.killed / n if n else None


def _describe(m: Mutant) -> dict[str, object]:
    return {
        "index": m.index,
        "line": m.line,
        "scope": m.scope,
        "operator": m.operator,
        "original": _squash(m.original),
        "replacement": _squash(m.replacement),
    }


def run_module(module: str, selected: list[Mutant], jobs: int, progress: bool) -> ModuleResult:
    """Run ``selected`` mutants of ``module`` and classify them."""
    tests = tuple(t for t in MODULES[module] if (REPO / t).exists())
    table = load_equivalents()
    with tempfile.TemporaryDirectory(prefix="omnipen-mut-") as tmp:
        base = Path(tmp)
        roots = [_copy_repo(base / f"w{k}") for k in range(jobs)]
        warm = base / "cache-base"
        verdict, baseline = _pytest(roots[0], tests, 1800.0, warm, keep=True)
        if verdict != "survived":
            raise SystemExit(f"{module}: the unmutated tests do not pass ({verdict})")
        result = ModuleResult(module, round(baseline, 1))
        timeout = 3.0 * baseline + 30.0
        original = (REPO / module).read_bytes()
        stale = {roots[0] / p.relative_to(REPO) for p in dependents(module)}
        to_run: list[Mutant] = []
        for m in selected:
            reason = equivalent_reason(m, table)
            if reason is None:
                to_run.append(m)
            else:
                result.equivalent += 1
                result.equivalents.append({**_describe(m), "reason": reason})
        free = list(range(jobs))

        def one(m: Mutant) -> tuple[Mutant, str, float]:
            slot = free.pop()
            root = roots[slot]
            try:
                (root / module).write_bytes(apply(m, original))
                cache = base / f"cache-{slot}-{m.index}"
                _warm_cache(warm, cache, stale)
                verdict, seconds = _pytest(root, tests, timeout, cache)
            finally:
                (root / module).write_bytes(original)
                free.append(slot)
            return m, verdict, seconds

        done = 0
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
            verdicts = map(one, to_run) if jobs == 1 else pool.map(one, to_run)
            for m, verdict, seconds in verdicts:
                done += 1
                result.mutant_s = round(result.mutant_s + seconds, 1)
                if verdict == "killed":
                    result.killed += 1
                elif verdict == "survived":
                    result.survived += 1
                    result.survivors.append(_describe(m))
                    if progress:
                        d = _describe(m)
                        print(f"\nsurvived {module}:{m.index} line {m.line} {m.scope} "
                              f"{m.operator}: {d['original']!r} -> {d['replacement']!r}",
                              file=sys.stderr)  # fmt: skip
                else:
                    result.timeout += 1
                    result.timeouts.append(_describe(m))
                if progress:
                    print(
                        f"\r{module}: {done}/{len(to_run)} killed {result.killed} "
                        f"survived {result.survived} timeout {result.timeout} "
                        f"({result.mutant_s / done:.0f} s/mutant)",
                        end="",
                        file=sys.stderr,
                        flush=True,
                    )
        if progress:
            print(file=sys.stderr)
    return result


def _select(
    module: str, ids: list[int] | None, max_mutants: int | None, sample: int | None, seed: int
) -> list[Mutant]:
    """The mutants to run: ``ids``, else a seeded random ``sample`` of that many (in index
    order), else all; then at most ``max_mutants``."""
    all_m = mutants(module)
    if ids is not None:
        return [all_m[i] for i in ids]
    if sample is not None and sample < len(all_m):
        picked = sorted(random.Random(f"{seed}:{module}").sample(range(len(all_m)), sample))
        all_m = [all_m[i] for i in picked]
    return all_m[:max_mutants]


def _sample_for(module: str, sample: int | None) -> int | None:
    if sample is None:
        return DEFAULT_SAMPLE.get(module)
    return sample or None  # --sample 0: every mutant


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--module", action="append", choices=sorted(MODULES), help="module(s) (default: all)"
    )
    ap.add_argument("--max-mutants", type=int, default=None, help="first N mutants per module")
    ap.add_argument(
        "--sample",
        type=int,
        default=None,
        help="a seeded random sample of K mutants per module (default: DEFAULT_SAMPLE in the "
        "tool, all for small modules; 0: all)",
    )
    ap.add_argument("--seed", type=int, default=14, help="seed of the sample (default 14)")
    ap.add_argument("--ids", default=None, help="comma-separated mutant indices (one module)")
    ap.add_argument("--jobs", type=int, default=1, help="parallel pytest runs (default 1)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--progress", action="store_true", help="progress on stderr even if not a tty")
    args = ap.parse_args(argv)
    modules = args.module or list(MODULES)
    ids = [int(x) for x in args.ids.split(",")] if args.ids else None
    if ids is not None and len(modules) != 1:
        ap.error("--ids needs exactly one --module")
    if args.list:
        table = load_equivalents()
        for module in modules:
            sample = _sample_for(module, args.sample)
            for m in _select(module, ids, args.max_mutants, sample, args.seed):
                eq = " [equivalent]" if equivalent_reason(m, table) else ""
                print(f"{module}:{m.index} line {m.line} {m.scope} {m.operator}: "
                      f"{_squash(m.original)!r} -> {_squash(m.replacement)!r}{eq}")  # fmt: skip
        return 0
    progress = sys.stderr.isatty() or args.progress
    results = []
    for mod in modules:
        sample = _sample_for(mod, args.sample) if ids is None else None
        selected = _select(mod, ids, args.max_mutants, sample, args.seed)
        result = run_module(mod, selected, args.jobs, progress)
        result.mutants = len(mutants(mod))
        result.selected = len(selected)
        if ids is not None:
            result.selection = f"ids {args.ids}"
        elif sample is not None and sample < result.mutants:
            result.selection = f"random sample of {sample}, seed {args.seed}"
        else:
            result.selection = "all"
        if args.max_mutants is not None:
            result.selection += f", first {args.max_mutants}"
        results.append(result)
    killed = sum(r.killed for r in results)
    survived = sum(r.survived for r in results)
    total: dict[str, object] = {
        "killed": killed,
        "survived": survived,
        "timeout": sum(r.timeout for r in results),
        "equivalent": sum(r.equivalent for r in results),
        "score": killed / (killed + survived) if killed + survived else None,
    }
    if args.json:
        out = {"modules": [{**dataclasses.asdict(r), "score": r.score} for r in results]}
        print(json.dumps({**out, "total": total}, indent=2))
        return 0
    rows = [
        (r.module, f"{r.selected}/{r.mutants}", r.killed, r.survived, r.timeout, r.equivalent,
         r.score, r.selection)
        for r in results
    ]  # fmt: skip
    rows.append(("total", "", killed, survived, sum(r.timeout for r in results),
                 sum(r.equivalent for r in results), killed / (killed + survived)
                 if killed + survived else None, ""))  # fmt: skip
    print(f"{'module':30} {'run':>7} {'killed':>6} {'survived':>8} {'timeout':>7} {'equiv':>5} "
          f"{'score':>6}  selection")  # fmt: skip
    for name, run, k, n, t, e, score, how in rows:
        shown = f"{score:.3f}" if score is not None else "-"
        print(f"{name:30} {run:>7} {k:6} {n:8} {t:7} {e:5} {shown:>6}  {how}")
    for r in results:
        for d in r.survivors:
            print(f"survived {r.module}:{d['index']} line {d['line']} {d['scope']} "
                  f"{d['operator']}: {d['original']!r} -> {d['replacement']!r}")  # fmt: skip
        for d in r.timeouts:
            print(f"timeout  {r.module}:{d['index']} line {d['line']} {d['operator']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
