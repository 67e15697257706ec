"""The binding's overhead and its scaling over threads (python/README.md, "Measured").

Simulates the paper's loose case (k_b1/k_b = 0.0055, 4000 rev/min), keeps 2^16 samples,
writes them to REC.npy for the Rust reference (`cargo run --release --example
diagnose_timing -- REC.npy 10240 4000`), then times `rotordx.diagnose` on them: the median
of single calls, and two threads each running the calls against one thread running both.

    python examples/python/timing.py /tmp/rec.npy
"""

import os
import statistics
import sys
import threading
import time

import numpy as np

import rotordx

N = 1 << 16
RPM = 4000.0


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else "rec.npy"
    r = rotordx.simulate(rpm=RPM, kb1_ratio=0.0055, settle_s=1.0, duration_s=N / 10240.0 + 0.01)
    y, z, fs = r["y_m"][:N].copy(), r["z_m"][:N].copy(), r["fs_hz"]
    np.save(path, np.stack([y, z], axis=1))
    call = lambda: rotordx.diagnose(y, z=z, fs_hz=fs, rpm=RPM)  # noqa: E731
    call()
    times = []
    for _ in range(20):
        t = time.perf_counter()
        call()
        times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    print(f"{N} samples: median {statistics.median(times):.2f} ms, best {times[0]:.2f} ms over 20 calls")
    # Five rounds of 400 calls in one thread against the same 400 shared by two threads
    # (about 1 s each), as examples/diagnose_timing.rs does in Rust.
    per_thread, rounds = 200, 5

    def work():
        for _ in range(per_thread):
            call()

    def steal_s():
        # The CPU time the hypervisor gave to other guests (/proc/stat, all CPUs; Linux).
        try:
            with open("/proc/stat") as f:
                return int(f.readline().split()[8]) / os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            return float("nan")

    ratios, busy, stolen = [], [], []
    for _ in range(rounds):
        t = time.perf_counter()
        work()
        work()
        one = time.perf_counter() - t
        ts = [threading.Thread(target=work) for _ in range(2)]
        t, cpu, st = time.perf_counter(), time.process_time(), steal_s()
        for th in ts:
            th.start()
        for th in ts:
            th.join()
        wall = time.perf_counter() - t
        ratios.append(one / wall)
        # Threads computing at once: 2.0 when neither waits (for the GIL or a CPU).
        busy.append((time.process_time() - cpu) / wall)
        stolen.append((steal_s() - st) / wall)
    text = " ".join(f"{r:.2f}" for r in ratios)
    print(
        f"{2 * per_thread} calls, two threads against one, {rounds} rounds: {text}x; "
        f"median {statistics.median(ratios):.2f}x"
    )
    print(
        "two-thread phase: CPU busy "
        + " ".join(f"{b:.2f}" for b in busy)
        + " of 2 cores; stolen by the hypervisor "
        + " ".join(f"{x:.2f}" for x in stolen)
        + " cores"
    )

if __name__ == "__main__":
    main()
