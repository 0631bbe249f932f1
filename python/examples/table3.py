"""Table III from Python: the paper's suite (Section IV) on the twin, hardware profile.

    python python/examples/table3.py [--profile ideal] [--law l1]
"""

import argparse

import lsms

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--profile", default="hardware", choices=["hardware", "ideal"])
p.add_argument("--law", default="paper", choices=["paper", "l1", "integral"])
a = p.parse_args()

report = lsms.suite(a.law, profile=a.profile)
print(f"Table III on the twin ({report.profile} profile, law {report.scenario.law})")
print(f"{'test':<10} {'max|e_i| [deg] i=0,1,2':>26}  {'mean|e_i| [deg] i=0,1,2':>26}")
for row in report.table3():
    mx = " ".join(f"{v:8.3f}" for v in row["max_deg"])
    mn = " ".join(f"{v:8.3f}" for v in row["mean_deg"])
    print(f"{row['test']:<10} {mx}  {mn}")
