"""Fig. 7 from Python: the elbow test on the twin, its tracking and its error, plotted with
matplotlib (`pip install matplotlib`).

    python python/examples/fig7.py [out.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lsms  # noqa: E402

flight = lsms.fly(test="elbow")
t, k = flight.ticks["t"], flight.ticks
fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
for j, name in enumerate(["waist", "shoulder", "elbow"]):
    a.plot(t, np.degrees(k["theta"][:, j]), label=f"θ{j} ({name})")
    a.plot(t, np.degrees(k["theta_d"][:, j]), "k--", lw=0.8)
    b.plot(t, np.degrees(k["e"][:, j]), label=f"e{j}")
a.set_ylabel("angle [deg]")
a.legend()
b.set_ylabel("error [deg]")
b.set_xlabel("t [s]")
b.legend()
fig.suptitle(f"Elbow test on the twin: max |e| = {np.round(flight.stats['max_deg'], 3)} deg")
out = sys.argv[1] if len(sys.argv) > 1 else "fig7.png"
fig.savefig(out, dpi=120)
print(out)
