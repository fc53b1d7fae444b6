"""run.mcap as ROS 2's tools read it (issue 34), on the three runs the issue names: the default
job, the full coverage (the spiral, ``--scenario full-coverage``) and an unknown-wall job. For
each: the messages rosbags decodes with its own ROS 2 Humble typestore (not the file's schemas),
and of those how many it encodes again to the same bytes; the messages its AnyReader reads from
the run folder as a rosbag2 bag; and, where node and tests/node's packages are installed, what
Foxglove's TypeScript readers decode.

Run:  python tools/ros2_conformance.py [--keep FOLDER]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from polishbot.cli.main import main as polishbot

ROOT = Path(__file__).resolve().parents[1]
NODE = ROOT / "tests" / "node"
RUNS = {
    "the default job": ["simulate"],
    "full coverage (the spiral)": ["simulate", "--scenario", "full-coverage"],
    "an unknown wall (scanned first)": ["simulate", "--drawing", "unknown"],
}


def check(folder: Path) -> str:
    """Return a line of what each reader decoded of the run in ``folder``."""
    from mcap.reader import make_reader

    store = get_typestore(Stores.ROS2_HUMBLE)
    total = decoded = same = 0
    with (folder / "run.mcap").open("rb") as fh:
        for schema, _, message in make_reader(fh).iter_messages():
            total += 1
            msg = store.deserialize_cdr(message.data, schema.name)
            decoded += 1
            same += store.serialize_cdr(msg, schema.name) == message.data
    bag = 0
    with AnyReader([folder], default_typestore=store) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            bag += 1
    line = (
        f"{total} messages; rosbags' Humble typestore decoded {decoded} ({100 * decoded / total:.1f} %), "
        f"{same} encoded again to the same bytes; as a rosbag2 bag {bag}"
    )
    if shutil.which("node") and (NODE / "node_modules" / "@mcap" / "core").is_dir():
        out = subprocess.run(
            ["node", str(NODE / "decode_mcap.mjs"), str(folder / "run.mcap")], capture_output=True, text=True,
            check=False,
        )  # fmt: skip
        got = json.loads(out.stdout)
        line += f"; Foxglove's readers {sum(got['counts'].values())}, failures {len(got['failures'])}"
    return line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", type=Path, help="keep the run folders here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep or Path(tmp)
        for i, (label, argv) in enumerate(RUNS.items()):
            out = base / f"run{i}"
            t0 = time.perf_counter()
            rc = polishbot([*argv, "--out", str(out)])
            print(f"{label} (exit {rc}, {time.perf_counter() - t0:.0f} s): {check(out)}", flush=True)


if __name__ == "__main__":
    main()
