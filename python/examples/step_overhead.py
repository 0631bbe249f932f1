"""The Python overhead of one `lsms.step` call beyond the Rust step: median over repeats of
(time of n calls of step - time of step_n(n)) / n, for a list and a numpy array as the command.

    python python/examples/step_overhead.py [n] [repeats]
"""

import statistics
import sys
import time

import numpy as np

import lsms

n = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 7
crane = lsms.Crane.load()
model = lsms.TwinModel(crane, profile="hardware", initial_theta=[0.0, 0.3, 0.6])
start = model.make_data()


def timed(f):
    d = start.copy()
    t0 = time.perf_counter()
    f(d)
    return (time.perf_counter() - t0) / n


def calls(w):
    def run(d):
        step = lsms.step
        for _ in range(n):
            step(model, d, w)
    return run


rust = [timed(lambda d: lsms.step_n(model, d, [0.0, 0.0, 0.0], n)) for _ in range(repeats)]
tuple_ = [timed(calls((0.0, 0.0, 0.0))) for _ in range(repeats)]
array = [timed(calls(np.zeros(3))) for _ in range(repeats)]
r = statistics.median(rust)
print(f"Rust step (step_n / n):        {1e6 * r:8.3f} us")
print(f"step() with a tuple, overhead: {1e6 * (statistics.median(tuple_) - r):8.3f} us")
print(f"step() with numpy, overhead:   {1e6 * (statistics.median(array) - r):8.3f} us")
