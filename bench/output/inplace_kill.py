#!/usr/bin/python3
"""Measures how often a kill -9 damages an HDF5 file that is modified in place, the strategy
RunOutput used before (open results.h5, append, flush, close at every output interval), to
motivate the present one (docs/output.md, "Crash safety").

A writer process opens the file, appends 50 rows to an extendable series and a group of six
20000-double datasets (one "snapshot"), closes it, and repeats; it is killed (SIGKILL) at a
random moment 0-0.5 s after its first close. Then the file is opened and every dataset read.
The writer spends all its time writing, so most kills land inside a write.

usage: /usr/bin/python3 bench/output/inplace_kill.py [KILLS] [DIR]      (defaults 300, /tmp)
"""
import os
import random
import signal
import sys
import time

import h5py
import numpy as np


def writer(path, ready):
    with h5py.File(path, "w") as f:
        f.create_group("snapshots")
        f.create_dataset("series/time", shape=(0,), maxshape=(None,), chunks=(1024,))
    open(ready, "w").close()
    i = 0
    while True:
        with h5py.File(path, "r+") as f:
            d = f["series/time"]
            n = d.shape[0]
            d.resize((n + 50,))
            d[n:] = np.arange(n, n + 50)
            g = f["snapshots"].create_group("%06d" % i)
            for k in range(6):
                g.create_dataset("a%d" % k, data=np.random.rand(20000))
            f.flush()
        i += 1


def damaged(path):
    try:
        with h5py.File(path, "r") as f:
            f.visititems(lambda name, obj: obj[()] if isinstance(obj, h5py.Dataset) else None)
            len(f["snapshots"])
        return None
    except Exception as e:  # noqa: BLE001 - any failure to read is the measurement
        return "%s: %s" % (type(e).__name__, str(e)[:120])


def main():
    kills = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    base = sys.argv[2] if len(sys.argv) > 2 else "/tmp"
    path, ready = os.path.join(base, "inplace_kill.h5"), os.path.join(base, "inplace_kill.ready")
    rng = random.Random(1)
    bad = []
    for k in range(kills):
        for p in (path, ready):
            if os.path.exists(p):
                os.remove(p)
        pid = os.fork()
        if pid == 0:
            try:
                writer(path, ready)
            finally:
                os._exit(1)
        while not os.path.exists(ready):
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.5))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        why = damaged(path)
        if why:
            bad.append(why)
            print("kill %d: damaged (%s)" % (k, why), flush=True)
    print("%d kills, %d damaged files (%.1f %%)" % (kills, len(bad), 100.0 * len(bad) / kills))


if __name__ == "__main__":
    main()
