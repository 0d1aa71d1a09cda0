#!/usr/bin/env python3
"""Whole `coload run` processes of experiments/tri_arm_circle.yaml, interleaved: no recording,
recording with the writer thread (the default), recording on one thread. Prints the medians of
process wall time and of the summary's `wall_time_s`, and the share of the recorded run's wall
time that recording costs (issue 5: at most 15 %).

    cargo build --release && scripts/bench_processes.py [ROUNDS]     # default 21 rounds, ~15 s

Complements `cargo bench --bench run` (the same runs in one process, back to back).
"""
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "coload"
VARIANTS = {"no_recording": "  mcap: false\n", "writer_thread": "", "one_thread": "  writer_thread: false\n"}


def main() -> int:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 21
    if not BIN.exists():
        print(f"{BIN} is missing: run `cargo build --release` first", file=sys.stderr)
        return 2
    text = (ROOT / "experiments" / "tri_arm_circle.yaml").read_text()
    scene = (ROOT / "models" / "tri_arm.xml").as_posix()
    text = text.replace("scene: ../models/tri_arm.xml", f"scene: {scene}")
    if "record:\n" not in text:
        print("experiments/tri_arm_circle.yaml has no `record:` section to extend", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="coload_bench_") as tmp:
        tmp = pathlib.Path(tmp)
        files = {}
        for name, extra in VARIANTS.items():
            files[name] = tmp / f"{name}.yaml"
            files[name].write_text(text.replace("record:\n", "record:\n" + extra, 1))
        process = {name: [] for name in VARIANTS}
        loop = {name: [] for name in VARIANTS}
        for _ in range(rounds):
            for name, f in files.items():
                out = tmp / f"out_{name}"
                t = time.perf_counter()
                subprocess.run([str(BIN), "run", str(f), "--out", str(out), "--quiet"], check=True, stdout=subprocess.DEVNULL)
                process[name].append(time.perf_counter() - t)
                loop[name].append(json.loads((out / "summary.json").read_text())["wall_time_s"])
    med = {name: statistics.median(v) for name, v in process.items()}
    for name in VARIANTS:
        print(f"{name:14s} process {1e3 * med[name]:7.1f} ms   summary wall_time_s {1e3 * statistics.median(loop[name]):7.1f} ms")
    base = med["no_recording"]
    print(f"recording share of the recorded run's wall time: writer thread {100 * (1 - base / med['writer_thread']):.1f} %,"
          f" one thread {100 * (1 - base / med['one_thread']):.1f} %  ({rounds} rounds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
