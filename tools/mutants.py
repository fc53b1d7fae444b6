"""Mutation testing of one module, on a seeded sample of its mutants.

    python tools/mutants.py src/polishbot/sim/blocks/supervisor.py \\
        --tests "tests/sim/test_supervisor.py" --area "tests/sim" --sample 60 --seed 777

Each mutant changes one expression of the module's code (not its docstrings, annotations,
imports or strings): a comparison flipped or loosened (``<`` → ``<=``, ``>``), an arithmetic
operator swapped, ``and`` ↔ ``or``, a ``not`` or a unary minus dropped, ``abs(x)`` → ``x``,
``min`` ↔ ``max``, a number changed (0 → 1, n → n + 1), ``True`` ↔ ``False``, a constant index
moved (``a[0]`` → ``a[1]``) or a call's argument replaced by its neighbour. The module's file is
rewritten in place with the mutant (it is restored afterwards, also on Ctrl-C), and the tests
run in a fresh process with a fresh numba cache (``NUMBA_CACHE_DIR``), so that no compiled code
of the unmutated source is reused: first ``--tests`` (the module's own), then, for the mutants
they miss, ``--area``. A mutant is *caught* when a test fails; otherwise it *survives*.

``--list`` prints every mutant without running anything. ``--only N [N ...]`` runs the mutants
of those numbers (as listed). The report ends with the survivors, to be judged equivalent or
answered with a test (docs/testing.md).
"""

from __future__ import annotations

import argparse
import ast
import copy
import os
import random
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

COMPARE_SWAPS: dict[type[ast.cmpop], list[type[ast.cmpop]]] = {
    ast.Lt: [ast.LtE, ast.Gt],
    ast.LtE: [ast.Lt, ast.GtE],
    ast.Gt: [ast.GtE, ast.Lt],
    ast.GtE: [ast.Gt, ast.LtE],
    ast.Eq: [ast.NotEq],
    ast.NotEq: [ast.Eq],
    ast.Is: [ast.IsNot],
    ast.IsNot: [ast.Is],
    ast.In: [ast.NotIn],
    ast.NotIn: [ast.In],
}
BINOP_SWAPS: dict[type[ast.operator], list[type[ast.operator]]] = {
    ast.Add: [ast.Sub],
    ast.Sub: [ast.Add],
    ast.Mult: [ast.Div],
    ast.Div: [ast.Mult],
    ast.FloorDiv: [ast.Div],
    ast.Mod: [ast.FloorDiv],
    ast.Pow: [ast.Mult],
    ast.BitAnd: [ast.BitOr],
    ast.BitOr: [ast.BitAnd],
}


@dataclass(frozen=True)
class Mutant:
    """One change: the source span it replaces (1-based lines, 0-based columns) and the text."""

    line: int
    col: int
    end_line: int
    end_col: int
    text: str
    what: str

    def apply(self, source: str) -> str:
        lines = source.splitlines(keepends=True)
        offsets = [0]
        for ln in lines:
            offsets.append(offsets[-1] + len(ln))

        # ast columns are UTF-8 byte offsets: convert within each line.
        def at(line: int, col: int) -> int:
            raw = lines[line - 1].encode()
            return offsets[line - 1] + len(raw[:col].decode())

        a, b = at(self.line, self.col), at(self.end_line, self.end_col)
        return source[:a] + self.text + source[b:]


def _skipped_ranges(tree: ast.Module) -> list[tuple[int, int]]:
    """Return the line ranges of docstrings, imports and ``__all__``: nothing to mutate there."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append((node.lineno, node.end_lineno or node.lineno))
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            body = node.body
            first = body[0] if body else None
            doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            if doc and isinstance(first.value.value, str):  # type: ignore[union-attr]
                out.append((first.lineno, first.end_lineno or first.lineno))  # type: ignore[union-attr]
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            out.append((node.lineno, node.end_lineno or node.lineno))
    return out


def _annotation_nodes(tree: ast.Module) -> set[int]:
    """Return the ids of every node inside an annotation (not code that runs)."""
    ids: set[int] = set()
    for node in ast.walk(tree):
        anns: list[ast.AST | None] = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            anns.append(node.returns)
            args = node.args
            for a in [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]:
                if a is not None:
                    anns.append(a.annotation)
        if isinstance(node, ast.AnnAssign):
            anns.append(node.annotation)
        for ann in anns:
            if ann is not None:
                ids.update(id(n) for n in ast.walk(ann))
    return ids


def _in_fstring(tree: ast.Module) -> set[int]:
    ids: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            ids.update(id(n) for n in ast.walk(node))
    return ids


def _variants(node: ast.AST) -> Iterator[tuple[ast.AST, str]]:
    """Yield (a mutated copy of ``node``, what changed)."""
    if isinstance(node, ast.Compare):
        for i, op in enumerate(node.ops):
            for new in COMPARE_SWAPS.get(type(op), []):
                m = copy.deepcopy(node)
                m.ops[i] = new()
                yield m, f"{type(op).__name__} → {new.__name__}"
    elif isinstance(node, ast.BinOp):
        for new in BINOP_SWAPS.get(type(node.op), []):
            m = copy.deepcopy(node)
            m.op = new()
            yield m, f"{type(node.op).__name__} → {new.__name__}"
    elif isinstance(node, ast.AugAssign):
        for new in BINOP_SWAPS.get(type(node.op), []):
            m = copy.deepcopy(node)
            m.op = new()
            yield m, f"{type(node.op).__name__}= → {new.__name__}="
    elif isinstance(node, ast.BoolOp):
        m = copy.deepcopy(node)
        m.op = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        yield m, f"{type(node.op).__name__} → {type(m.op).__name__}"
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub)):
        if not (isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant)):
            yield copy.deepcopy(node.operand), f"{type(node.op).__name__} dropped"
    elif isinstance(node, ast.Constant):
        v = node.value
        if isinstance(v, bool):
            yield ast.Constant(not v), f"{v} → {not v}"
        elif isinstance(v, int):
            yield ast.Constant(v + 1), f"{v} → {v + 1}"
            if v != 0:
                yield ast.Constant(0), f"{v} → 0"
        elif isinstance(v, float):
            new = 1.0 if v == 0.0 else v * 2.0
            yield ast.Constant(new), f"{v!r} → {new!r}"
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        name = node.func.id
        if name == "abs" and len(node.args) == 1:
            yield copy.deepcopy(node.args[0]), "abs(x) → x"
        if name in ("min", "max"):
            m = copy.deepcopy(node)
            m.func = ast.Name("max" if name == "min" else "min", ast.Load())
            yield m, f"{name} → {'max' if name == 'min' else 'min'}"
        for i in range(len(node.args) - 1):
            if ast.dump(node.args[i]) != ast.dump(node.args[i + 1]):
                m = copy.deepcopy(node)
                m.args[i] = copy.deepcopy(node.args[i + 1])
                yield m, f"{name}'s argument {i} → its argument {i + 1}"
    elif isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
        idx = node.slice.value
        if isinstance(idx, int) and not isinstance(idx, bool):
            m = copy.deepcopy(node)
            m.slice = ast.Constant(idx + 1)
            yield m, f"[{idx}] → [{idx + 1}]"


def mutants(source: str) -> list[Mutant]:
    """Return every mutant of the module ``source``, in the order of the source."""
    tree = ast.parse(source)
    skipped = _skipped_ranges(tree)
    quiet = _annotation_nodes(tree) | _in_fstring(tree)
    out: list[Mutant] = []
    for node in ast.walk(tree):
        if id(node) in quiet or not hasattr(node, "lineno"):
            continue
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            continue
        line = node.lineno
        if any(a <= line <= b for a, b in skipped):
            continue
        for new, what in _variants(node):
            if isinstance(node, ast.AugAssign):
                text = ast.unparse(new)
            else:
                text = ast.unparse(ast.Expression(new)) if not isinstance(new, ast.expr) else ast.unparse(new)
                if isinstance(node, ast.expr):
                    text = f"({text})"
            out.append(
                Mutant(line, node.col_offset, node.end_lineno or line, node.end_col_offset or 0, text, what)
            )
    out.sort(key=lambda m: (m.line, m.col, m.what))
    # A mutant whose text does not parse (or changes nothing) is dropped.
    good = []
    for m in out:
        changed = m.apply(source)
        if changed == source:
            continue
        try:
            ast.parse(changed)
        except SyntaxError:
            continue
        good.append(m)
    return good


def _run(tests: list[str], timeout: float) -> bool:
    """Return whether the tests pass, in a fresh process and numba cache."""
    with tempfile.TemporaryDirectory(prefix="mutant-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "MUTANT_UNDER_TEST": "1"}
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests]
        try:
            done = subprocess.run(cmd, env=env, capture_output=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            return False  # a mutant that hangs the tests is caught (they would fail in CI)
        if done.returncode == 5:  # pytest collected nothing: no test ran, so none caught it
            raise SystemExit(f"no tests collected by: {' '.join(tests)}")
        return done.returncode == 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("module", type=Path)
    ap.add_argument("--tests", default="", help="pytest's arguments for the module's own tests")
    ap.add_argument("--area", default="", help="pytest's arguments for the area's tests")
    ap.add_argument("--sample", type=int, default=0, help="how many mutants (0: all)")
    ap.add_argument("--seed", type=int, default=777)
    ap.add_argument("--only", nargs="*", type=int, default=None)
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--timeout", type=float, default=900.0)
    args = ap.parse_args()
    path: Path = args.module
    original = path.read_text()
    every = mutants(original)
    numbered = list(enumerate(every))
    if args.only is not None:
        chosen = [numbered[i] for i in args.only]
    elif args.sample and args.sample < len(every):
        chosen = sorted(random.Random(args.seed).sample(numbered, args.sample))
    else:
        chosen = numbered
    if args.list:
        for i, m in chosen:
            print(f"{i:4d}  line {m.line:4d}  {m.what:<40}  {m.text[:70]}")
        print(f"{len(chosen)} of {len(every)} mutants")
        return 0
    if not args.tests:
        ap.error("--tests is required to run the mutants")
    backup = path.with_suffix(path.suffix + ".mutant-backup")
    shutil.copy2(path, backup)

    def restore(*_: object) -> None:
        shutil.copy2(backup, path)
        raise SystemExit(130)

    signal.signal(signal.SIGTERM, restore)
    caught = 0
    survivors: list[tuple[int, Mutant]] = []
    t0 = time.time()
    try:
        for n, (i, m) in enumerate(chosen, 1):
            path.write_text(m.apply(original))
            killed = not _run(shlex.split(args.tests), args.timeout)
            how = "its tests"
            if not killed and args.area:
                killed = not _run(shlex.split(args.area), args.timeout)
                how = "the area's tests"
            caught += killed
            if not killed:
                survivors.append((i, m))
            state = f"caught by {how}" if killed else "SURVIVED"
            print(f"[{n}/{len(chosen)}] #{i} line {m.line}: {m.what}: {state}", flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
    finally:
        shutil.copy2(backup, path)
        backup.unlink()
    total = caught + len(survivors)
    print(f"\n{path}: {caught} of {total} caught ({100.0 * caught / max(total, 1):.1f} %), "
          f"{time.time() - t0:.0f} s; seed {args.seed}, {len(every)} mutants in all")  # fmt: skip
    for i, m in survivors:
        print(f"  survivor #{i} line {m.line}: {m.what}: {m.text[:90]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
