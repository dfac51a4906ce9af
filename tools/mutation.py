"""Mutation testing for the core modules: does the suite notice a small, deliberate bug?

For each listed module the tool enumerates mutants from the module's AST (an operator swapped,
a comparison's edge moved, a constant off by one, a clamp or round-half-up removed, a state
write deleted), applies each one to a temporary copy of the repo (never to the working tree)
and runs there, with ``pytest -x`` at nice 15, the module's tests (``MODULES``) that ran
the mutated lines in the unmutated run (coverage), cheapest and most-killing first.
A mutant is *killed* if a test fails, *survived* if all pass, *timeout* if the run exceeds its
limit.  Mutants listed in tools/mutation_equivalents.toml (equivalent: no test can tell them
apart, with the reason) are counted as *equivalent* and not run.

numba: the unmutated run fills a cache directory; each mutant gets a copy of it without the
kernels of the mutated module and of every module that imports it, directly or not (numba's
own cache only re-validates a kernel against its own file, see firmware_model/_jitcache.py,
so a kernel that inlined mutated code must go).  Bytecode is cached, except the mutated
module's; a fixed hypothesis seed.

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

From about 3 s a protocol mutant to 45 s a ctrl_fixed one (wall, 2 shared cores; a firmware
mutant recompiles the kernels that depend on it); the default samples of all seven modules
took 27 minutes (docs/TESTING.md).  One run at a time.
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
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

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
        "tests/firmware/test_ctrl_registers.py",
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

_RECORD_TESTS = ("tests/emulator/test_emu_paper_record.py", "tests/emulator/test_emu_device.py")
_PLANT_TESTS = ("tests/firmware/test_plant_profiles.py", "tests/firmware/test_plant.py")
#: Modules ``--module`` may name that the default run (issue 14's seven above) leaves out.
OTHER_MODULES: dict[str, tuple[str, ...]] = {
    "host/planner/motion.py": ("tests/planner/test_motion.py",),
    "host/client/outputs.py": ("tests/client/test_report_errors.py",),
    "firmware_model/metrics.py": (
        "tests/firmware/test_metrics.py",
        "tests/client/test_report_errors.py",
    ),
    "firmware_model/emulator/device.py": (
        "tests/emulator/test_emu_free_run.py",
        "tests/emulator/test_emu_device.py",
        "tests/emulator/test_emu_schedule.py",
        "tests/emulator/test_emu_versions.py",
        "tests/emulator/test_emu_answer_wait.py",
    ),
    "firmware_model/emulator/record.py": _RECORD_TESTS,
    "firmware_model/emulator/replay.py": _RECORD_TESTS,
    "protocol/provenance.py": _RECORD_TESTS,
    "firmware_model/plant_profile.py": _PLANT_TESTS,
    "firmware_model/plant.py": _PLANT_TESTS,
    "protocol/outfiles.py": ("tests/test_argtypes.py",),
    "host/planner/config.py": ("tests/planner/test_trajectory.py", "tests/e2e/test_cli.py"),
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

#: Niceness of every pytest run (the machine is shared); absolute: under ``nice -n 15 python
#: tools/mutation.py`` the runs stay at 15 (``nice`` adds to the caller's, which gave 19).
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
    end_line: int = 0  # last line of the replaced text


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
        first, last = node.lineno, node.end_lineno  # type: ignore[attr-defined]
        out.append(
            Mutant(module, len(out), first, scope, operator, original, new, (start, end), last)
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


def _has_kernels(paths: set[Path]) -> bool:
    """Whether any of ``paths`` defines a numba kernel (whose cached code could inline a
    mutant); if none does, every mutant can share the unmutated run's cache unchanged."""
    return any("njit" in p.read_text() for p in paths)


#: pytest plugin written to the run's temporary directory and loaded with ``-p``: each test's
#: outcome and duration (setup + call + teardown) to ``OMNIPEN_MUTATION_REPORT``, and, in the
#: unmutated run, the lines of the mutated module each test runs (coverage contexts named by
#: node id; lines run outside any test, at import, get the empty context).
_PLUGIN = """
import json
import os

import pytest

_COV = None
if os.environ.get("OMNIPEN_MUTATION_COVER"):
    import coverage

    _COV = coverage.Coverage(
        data_file=os.environ["OMNIPEN_MUTATION_COVER"],
        include=[os.environ["OMNIPEN_MUTATION_TARGET"]],
        config_file=False,
    )
    _COV.start()
_TESTS = {}


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if _COV is not None:
        _COV.switch_context(item.nodeid)
    try:
        return (yield)
    finally:
        if _COV is not None:
            _COV.switch_context("")


def pytest_runtest_logreport(report):
    row = _TESTS.setdefault(report.nodeid, [0.0, False])
    row[0] += report.duration
    row[1] = row[1] or report.failed


def pytest_collectreport(report):
    if report.failed:
        _TESTS.setdefault(report.nodeid or "<collection>", [0.0, True])


def pytest_sessionfinish(session, exitstatus):
    if _COV is not None:
        _COV.stop()
        _COV.save()
    with open(os.environ["OMNIPEN_MUTATION_REPORT"], "w") as f:
        json.dump(_TESTS, f)
"""
_PLUGIN_NAME = "_omnipen_mutation_plugin"


@dataclasses.dataclass
class Run:
    """One pytest run: verdict, wall seconds, and per test node id [seconds, failed] (empty if
    the process died before reporting, e.g. a segfault in a jitted kernel)."""

    verdict: str
    seconds: float
    tests: dict[str, list[float | bool]]
    cpu: float = 0.0  # user + system seconds of the run (wall time depends on the load)

    @property
    def killer(self) -> str | None:
        """The node id of the first failing test (``-x``: the only one), if known."""
        return next((t for t, (_, failed) in self.tests.items() if failed), None)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _drop_bytecode(prefix: Path, source: Path) -> None:
    """Delete cached bytecode of ``source`` under the pycache ``prefix``.

    Bytecode is cached for everything else (pytest re-writing the asserts of ~90 modules cost
    ~5 s a run without it), but a .pyc is validated by its source's mtime in whole seconds and
    its size: a mutant of the same size written within the same second would reuse the
    previous one's code.  So the mutated module is always compiled afresh."""
    for pyc in (prefix / str(source.parent).lstrip(os.sep)).glob(f"{source.stem}.*.pyc"):
        pyc.unlink()


def _pytest(
    root: Path,
    tests: Sequence[str],
    timeout: float,
    cache: Path,
    target: Path,
    keep: bool = False,
    cover: Path | None = None,
) -> Run:
    """Run ``tests`` (files or node ids, in that order) in a fresh interpreter in the copy at
    ``root``, at ``nice 15``, stopping at the first failure.  ``cache`` is the numba cache
    directory, deleted afterwards unless ``keep``; ``target`` is the mutated module (its
    bytecode is never reused); with ``cover``, coverage of ``target`` per test goes to that
    data file.

    (A fork of a preloaded parent was tried and gave wrong verdicts: some state leaked
    between consecutive mutants, so every run is a new process.)"""
    plugin_dir = root.parent / "plugin"
    if not (plugin_dir / f"{_PLUGIN_NAME}.py").exists():
        plugin_dir.mkdir(exist_ok=True)
        (plugin_dir / f"{_PLUGIN_NAME}.py").write_text(_PLUGIN)
    report = root.parent / "report.json"
    report.unlink(missing_ok=True)
    _drop_bytecode(root.parent / "pycache", target)
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # see _drop_bytecode
    env.update(
        PYTHONPATH=f"{root}{os.pathsep}{plugin_dir}",
        PYTHONPYCACHEPREFIX=str(root.parent / "pycache"),
        NUMBA_CACHE_DIR=str(cache),
        HYPOTHESIS_PROFILE="ci",
        HYPOTHESIS_SEED="0",
        OMNIPEN_MUTATION_REPORT=str(report),
    )
    if cover is not None:
        env.update(OMNIPEN_MUTATION_COVER=str(cover), OMNIPEN_MUTATION_TARGET=str(target))
    cmd = ["nice", "-n", str(max(0, NICE - os.nice(0))), sys.executable, "-m", "pytest", "-x", "-q",
           "-p", "no:cacheprovider", "-p", _PLUGIN_NAME, "-o", "addopts=", "--no-header",
           *tests]  # fmt: skip
    t0, cpu0 = time.monotonic(), _children_cpu()
    log = os.environ.get("MUTATION_LOG")
    try:
        with open(log or os.devnull, "a") as out:
            proc = subprocess.run(
                cmd, cwd=root, env=env, timeout=timeout, stdout=out, stderr=out, check=False
            )
    except subprocess.TimeoutExpired:
        return Run("timeout", time.monotonic() - t0, {}, _children_cpu() - cpu0)
    finally:
        if not keep:
            shutil.rmtree(cache, ignore_errors=True)
    elapsed, cpu = time.monotonic() - t0, _children_cpu() - cpu0
    seen = json.loads(report.read_text()) if report.exists() else {}
    code = proc.returncode
    if code == 0:
        return Run("survived", elapsed, seen, cpu)
    if code in (1, 2, 3) or code < 0:  # failed / collection error / exception / signal (a
        return Run("killed", elapsed, seen, cpu)  # jitted kernel out of bounds can segfault)
    if code == 4 and any(failed for _, failed in seen.values()):
        # A test file that no longer imports, with node ids given: pytest then also finds
        # no collector for them and exits 4 ("usage error") instead of 2.
        return Run("killed", elapsed, seen, cpu)
    raise RuntimeError(f"pytest exited {code} in {root}: {' '.join(cmd[:12])} ...")


@dataclasses.dataclass
class TestPlan:
    """Which of a module's tests to run on a mutant, and in which order.

    From the unmutated run: every test's node id (in file order) and seconds, and for each line
    of the module the tests that ran it (coverage).  A mutant runs only the tests that ran one
    of its lines: a test that never executes the mutated code cannot see the mutant (the run
    is deterministic: fixed seeds, no wall-time asserts), so this skips no kill, bar one
    through state left behind by another test.  Lines run at import, and lines coverage cannot
    see (numba kernels run as machine code), run every test.  The order is cheapest first,
    where a test that has already killed mutants counts as cheaper (seconds / (1 + kills)):
    ``-x`` stops at the first failure."""

    order: list[str]
    seconds: dict[str, float]
    lines: dict[int, set[str]]
    kills: dict[str, int] = dataclasses.field(default_factory=dict)
    verified: dict[str, bool] = dataclasses.field(default_factory=dict)

    def ranked(self, tests: set[str] | list[str]) -> list[str]:
        position = {t: k for k, t in enumerate(self.order)}
        return sorted(
            (t for t in tests if t in position),
            key=lambda t: (self.seconds[t] / (1 + self.kills.get(t, 0)), position[t]),
        )

    def for_mutant(self, m: Mutant) -> tuple[list[str], bool]:
        """The tests to run on ``m``, and whether that is a covering subset (False: all)."""
        hit: set[str] = set()
        for line in range(m.line, max(m.line, m.end_line) + 1):
            contexts = self.lines.get(line, set())
            if "" in contexts:  # run at import: every test depends on it
                return self.ranked(self.order), False
            hit |= contexts
        if not hit:  # not seen by coverage (a jitted kernel, or dead code): run them all
            return self.ranked(self.order), False
        return self.ranked(hit), True

    def seconds_of(self, tests: Sequence[str]) -> float:
        return sum(self.seconds[t] for t in tests)


def _python_functions(path: Path) -> bool:
    """Whether the module defines a function or method that is not a numba kernel (coverage
    sees only those; a module of kernels alone is not measured: every mutant runs all tests)."""
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            names = {ast.unparse(d).split("(")[0] for d in node.decorator_list}
            if not names & {"njit", "numba.njit", "jit", "numba.jit"}:
                return True
    return False


def _plan(run: Run, cover: Path | None, target: Path) -> TestPlan:
    """The test plan from the unmutated run's report and coverage data (if measured)."""
    lines: dict[int, set[str]] = {}
    if cover is not None:
        import coverage  # only needed here; the runs import it through the plugin

        data = coverage.CoverageData(basename=str(cover))
        data.read()
        for line, contexts in data.contexts_by_lineno(str(target)).items():
            lines[line] = set(contexts)
    order = [t for t in run.tests if "::" in t]
    return TestPlan(order, {t: float(run.tests[t][0]) for t in order}, lines)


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
    mutant_cpu_s: float = 0.0  # CPU seconds of those runs
    narrowed: int = 0  # mutants run on the tests covering their lines only (not all tests)
    tests: int = 0  # tests of the module (node ids in the unmutated run)
    killed_by: dict[int, str] = dataclasses.field(default_factory=dict)  # index -> test
    survivors: list[dict[str, object]] = dataclasses.field(default_factory=list)
    timeouts: list[dict[str, object]] = dataclasses.field(default_factory=list)
    equivalents: list[dict[str, object]] = dataclasses.field(default_factory=list)

    @property
    def score(self) -> float | None:
        n = self.killed + self.survived
        return self.killed / n if n else None

    @property
    def per_mutant_s(self) -> float | None:
        n = self.killed + self.survived + self.timeout
        return round(self.mutant_s / n, 1) if n else None

    @property
    def per_mutant_cpu_s(self) -> float | None:
        n = self.killed + self.survived + self.timeout
        return round(self.mutant_cpu_s / n, 1) if n else None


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
    files = tuple(t for t in {**MODULES, **OTHER_MODULES}[module] if (REPO / t).exists())
    table = load_equivalents()
    with tempfile.TemporaryDirectory(prefix="omnipen-mut-") as tmp:
        base = Path(tmp)
        roots = [_copy_repo(base / f"w{k}") for k in range(jobs)]
        warm = base / "cache-base"
        target = roots[0] / module
        cover = base / "coverage" if _python_functions(REPO / module) else None
        first = _pytest(roots[0], files, 3600.0, warm, target, True, cover)
        if first.verdict != "survived":
            raise SystemExit(f"{module}: the unmutated tests do not pass ({first.verdict})")
        plan = _plan(first, cover, target)
        startup = max(0.0, first.seconds - plan.seconds_of(plan.order))
        result = ModuleResult(module, round(first.seconds, 1), tests=len(plan.order))
        original = (REPO / module).read_bytes()
        stale = {roots[0] / p.relative_to(REPO) for p in dependents(module)}
        share_cache = not _has_kernels(stale)
        to_run: list[Mutant] = []
        for m in selected:
            reason = equivalent_reason(m, table)
            if reason is None:
                to_run.append(m)
            else:
                result.equivalent += 1
                result.equivalents.append({**_describe(m), "reason": reason})
        free = list(range(jobs))

        def mutant_run(slot: int, m: Mutant, tests: Sequence[str]) -> Run:
            root = roots[slot]
            # The timeout: 3x what these tests took unmutated (under coverage), plus 30 s.
            limit = 3.0 * (startup + plan.seconds_of(tests) if tests else first.seconds) + 30.0
            try:
                (root / module).write_bytes(apply(m, original))
                if share_cache:
                    return _pytest(root, tests or files, limit, warm, root / module, keep=True)
                cache = base / f"cache-{slot}-{m.index}"
                _warm_cache(warm, cache, stale)
                return _pytest(root, tests or files, limit, cache, root / module)
            finally:
                (root / module).write_bytes(original)

        def one(m: Mutant) -> tuple[Mutant, Run, bool]:
            slot = free.pop()
            try:
                tests, narrowed = plan.for_mutant(m)
                try:
                    run = mutant_run(slot, m, tests)
                except RuntimeError:  # pytest refused the node ids: run the files, in order
                    run, narrowed = mutant_run(slot, m, []), False
                killer = run.killer
                if run.verdict == "killed" and killer is not None and "::" in killer:
                    spent = 0.0
                    if killer not in plan.verified:  # does it pass alone, unmutated?
                        alone = _pytest(
                            roots[slot], [killer], 3600.0, warm, roots[slot] / module, True
                        )
                        plan.verified[killer] = alone.verdict == "survived"
                        spent += alone.seconds
                    if plan.verified[killer]:
                        plan.kills[killer] = plan.kills.get(killer, 0) + 1
                    else:  # it fails on its own: judge the mutant on the files, in order
                        spent += run.seconds
                        run, narrowed = mutant_run(slot, m, []), False
                    run.seconds += spent
            finally:
                free.append(slot)
            return m, run, narrowed

        done = 0
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
            verdicts = map(one, to_run) if jobs == 1 else pool.map(one, to_run)
            for m, run, narrowed in verdicts:
                done += 1
                result.narrowed += narrowed
                result.mutant_s = round(result.mutant_s + run.seconds, 1)
                result.mutant_cpu_s = round(result.mutant_cpu_s + run.cpu, 1)
                if run.verdict == "killed":
                    result.killed += 1
                    result.killed_by[m.index] = run.killer or "(no report: the process died)"
                elif run.verdict == "survived":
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
                        f"({result.mutant_s / done:.1f} s/mutant)",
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
        "--module",
        action="append",
        choices=sorted({**MODULES, **OTHER_MODULES}),
        help="module(s) (default: the seven of MODULES)",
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
    started, cpu_started = time.monotonic(), _children_cpu()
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
        "wall_s": round(time.monotonic() - started, 1),
        "cpu_s": round(_children_cpu() - cpu_started, 1),
    }
    if args.json:
        out = {
            "modules": [
                {
                    **dataclasses.asdict(r),
                    "score": r.score,
                    "per_mutant_s": r.per_mutant_s,
                    "per_mutant_cpu_s": r.per_mutant_cpu_s,
                }
                for r in results
            ]
        }
        print(json.dumps({**out, "total": total}, indent=2))
    _print_table(results, total, sys.stderr if args.json else sys.stdout)
    return 0


def _print_table(results: list[ModuleResult], total: dict[str, object], file: TextIO) -> None:
    """The figures as a table (on stderr with ``--json``, so that one run gives both)."""

    def out(text: str) -> None:
        print(text, file=file)

    out(f"{'module':30} {'run':>7} {'killed':>6} {'survived':>8} {'timeout':>7} {'equiv':>5} "
        f"{'score':>6} {'s/mut':>5} {'cpu/mut':>7}  selection")  # fmt: skip
    for r in results:
        shown = f"{r.score:.3f}" if r.score is not None else "-"
        per = f"{r.per_mutant_s:.1f}" if r.per_mutant_s is not None else "-"
        cpu = f"{r.per_mutant_cpu_s:.1f}" if r.per_mutant_cpu_s is not None else "-"
        run = f"{r.selected}/{r.mutants}"
        out(f"{r.module:30} {run:>7} {r.killed:6} {r.survived:8} {r.timeout:7} "
            f"{r.equivalent:5} {shown:>6} {per:>5} {cpu:>7}  {r.selection}")  # fmt: skip
    score = total["score"]
    shown = f"{score:.3f}" if isinstance(score, float) else "-"
    took = f"({total['wall_s']} s wall, {total['cpu_s']} s CPU)"
    out(f"{'total':30} {'':>7} {total['killed']:6} {total['survived']:8} {total['timeout']:7} "
        f"{total['equivalent']:5} {shown:>6}  {took}")  # fmt: skip
    for r in results:
        if r.selection.startswith("ids "):  # chosen mutants: say which test killed each
            for index, test in r.killed_by.items():
                out(f"killed   {r.module}:{index} by {test}")
        for d in r.survivors:
            out(f"survived {r.module}:{d['index']} line {d['line']} {d['scope']} "
                f"{d['operator']}: {d['original']!r} -> {d['replacement']!r}")  # fmt: skip
        for d in r.timeouts:
            out(f"timeout  {r.module}:{d['index']} line {d['line']} {d['operator']}")


if __name__ == "__main__":
    raise SystemExit(main())
