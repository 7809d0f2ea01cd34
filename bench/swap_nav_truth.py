#!/usr/bin/python3
"""A copy of a simulated session whose navigation is partly the simulator's truth.

    bench/swap_nav_truth.py SESSION OUT {attitude|position|all}

Writes OUT with nav0/data.csv rebuilt from SESSION's nav0/data.csv, its roll/pitch/yaw
("attitude"), lat/lon/alt ("position") or both ("all") replaced by truth/nav_truth.csv's (the
same timestamps, row by row; the std columns stay), and links to everything else (cameras,
targets, truth, session.yaml). Selfcal on OUT against selfcal on SESSION tells which part of the
navigation error moves a result (docs/selfcal.md "What decides the common focal scale"). OUT must
not exist.
"""
import os
import sys


def main(argv):
    if len(argv) != 4 or argv[3] not in ("attitude", "position", "all"):
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    src, out, mode = argv[1:4]
    nav_path = os.path.join(src, "nav0", "data.csv")
    truth_path = os.path.join(src, "truth", "nav_truth.csv")
    for p in (nav_path, truth_path):
        if not os.path.isfile(p):
            print(f"swap_nav_truth: {p}: not found (a simulated session has both)", file=sys.stderr)
            return 2
    if os.path.exists(out):
        print(f"swap_nav_truth: {out}: exists; not overwritten", file=sys.stderr)
        return 2
    with open(nav_path) as f:
        nav = f.read().splitlines()
    with open(truth_path) as f:
        truth = f.read().splitlines()
    if len(nav) != len(truth):
        print(f"swap_nav_truth: {nav_path} has {len(nav)} lines, {truth_path} {len(truth)}",
              file=sys.stderr)
        return 2
    # Columns: timestamp, lat, lon, alt, roll, pitch, yaw, ... in both files.
    columns = {"attitude": slice(4, 7), "position": slice(1, 4), "all": slice(1, 7)}[mode]
    rows = [nav[0]]
    for k, (a, b) in enumerate(zip(nav[1:], truth[1:]), start=2):
        n, t = a.split(","), b.split(",")
        if n[0] != t[0]:
            print(f"swap_nav_truth: line {k}: timestamps differ ({n[0]} vs {t[0]})",
                  file=sys.stderr)
            return 2
        n[columns] = t[columns]
        rows.append(",".join(n))
    os.makedirs(os.path.join(out, "nav0"))
    with open(os.path.join(out, "nav0", "data.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    for name in sorted(os.listdir(src)):
        if name != "nav0":
            os.symlink(os.path.abspath(os.path.join(src, name)), os.path.join(out, name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
