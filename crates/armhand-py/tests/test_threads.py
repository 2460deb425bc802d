"""Threads and Ctrl-C: long calls release the GIL, concurrent calls agree with serial ones,
and Ctrl-C during a sweep raises KeyboardInterrupt promptly and leaves no worker thread."""

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np

import armhand
from armhand import Scenario


def test_long_calls_release_the_gil():
    done = threading.Event()
    ticks = 0

    def work():
        armhand.sweep(samples=300, seed=5, threads=1)
        done.set()

    th = threading.Thread(target=work)
    th.start()
    while not done.is_set():
        ticks += 1
    th.join()
    # With the GIL held for the whole sweep, this thread could not have run in between.
    assert ticks > 10_000, ticks


def test_concurrent_calls_agree_with_serial_ones():
    s = Scenario.default()
    want_run = armhand.run(s).trajectory["e_xy"]
    want_sweep = armhand.sweep(s, samples=24, seed=2, threads=2)["endpoint_error_max_m"]
    got = {}

    def job(i):
        if i % 2:
            got[i] = armhand.run(s).trajectory["e_xy"]
        else:
            got[i] = armhand.sweep(s, samples=24, seed=2, threads=1 + i % 3)["endpoint_error_max_m"]

    threads = [threading.Thread(target=job, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i, v in got.items():
        want = want_run if i % 2 else want_sweep
        assert np.array_equal(v, want, equal_nan=True), i


SCRIPT = r"""
import json, os, signal, threading, time
import armhand

def tasks():
    return len(os.listdir("/proc/self/task"))

before = tasks()
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t0 = time.monotonic()
try:
    armhand.sweep(samples=2_000_000, seed=0, threads=2)
    outcome = "finished"
except KeyboardInterrupt:
    outcome = "interrupted"
elapsed = time.monotonic() - t0
deadline = time.monotonic() + 5.0
while tasks() > before and time.monotonic() < deadline:
    time.sleep(0.05)
print(json.dumps({"outcome": outcome, "elapsed": elapsed, "before": before, "after": tasks()}))
"""


def test_ctrl_c_stops_a_sweep_cleanly():
    p = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["outcome"] == "interrupted"
    assert r["elapsed"] < 10.0  # 2,000,000 samples would take about 20 minutes
    assert r["after"] <= r["before"], r  # the workers are gone


def test_progress_callback():
    seen = []
    armhand.sweep(samples=130, seed=1, threads=1, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (130, 130) and seen[0] == (64, 130)
