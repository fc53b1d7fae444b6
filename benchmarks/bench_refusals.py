"""Benchmark: how soon each bad input of the corpus (tests/cli/bad_inputs.py) is refused, each in
a fresh process, as a user runs it; against the interpreter's start-up with ``polishbot
--version`` measured in the same run.

Issue 16's bound: every refusal within 2 s of the command's start. The tests hold that no work
starts before a refusal (tests/cli/test_bad_input_everywhere.py); this measures the time.

Run:  python benchmarks/bench_refusals.py [--workers 2] [--every 1]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.cli.bad_inputs import CASES


def _run(argv: list[str], files: dict[str, str | bytes]) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as d:
        for name, content in files.items():
            f = Path(d) / name
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_bytes(content) if isinstance(content, bytes) else f.write_text(content, encoding="utf-8")
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "polishbot.cli.main", *argv], cwd=d, capture_output=True)
        return time.perf_counter() - t0, r.returncode


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--every", type=int, default=1, help="time every N-th case")
    args = ap.parse_args()
    start = min(_run(["--version"], {})[0] for _ in range(3))
    names = sorted(CASES)[:: args.every]
    with ThreadPoolExecutor(args.workers) as ex:
        times = dict(zip(names, ex.map(lambda n: _run(*CASES[n]), names), strict=True))
    slow = sorted(times.items(), key=lambda kv: -kv[1][0])
    print(f"interpreter start-up (polishbot --version): {start:.2f} s")
    print(f"{len(times)} refusals, {args.workers} at a time; the slowest:")
    for name, (t, rc) in slow[:10]:
        print(f"  {t:5.2f} s  ({t / start:4.1f}x start-up)  exit {rc}  {name}")
    over = [n for n, (t, _) in times.items() if t > 2.0]
    wrong = [n for n, (_, rc) in times.items() if rc != 2]
    print(f"over 2 s: {len(over)}; not exit 2: {len(wrong)}")


if __name__ == "__main__":
    main()
