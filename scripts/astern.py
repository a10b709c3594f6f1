#!/usr/bin/env python3
"""Per-vessel manoeuvre statistics of trajectory logs (the 10 Hz CSV of `gracht run` and of a
suite's `trajectories/` folder): seconds slower than 0.4 m/s, seconds going astern (moving faster
than 0.1 m/s with the velocity more than 0.05 m/s against the heading), and the total heading
change over the episode. RESULTS.md uses it to read the failures and rule violations of the
suites (Python standard library only).

    scripts/astern.py runs/low/trajectories/prinsengracht-019.ia-mppi-cvm.csv
    scripts/astern.py --summary 20 runs/low/trajectories/*.csv

With `--summary S`, one line per method and map: in how many episodes some vessel went astern
for at least S seconds. With `--closest`, one line per method: the closest centre-to-centre
distance of any two vessels per episode (median, 10th percentile, lowest, episodes under 6 m).

    scripts/astern.py --closest runs/decoupled/trajectories/*.mppi-lbm.csv
"""

import collections
import csv
import math
import os
import sys


def closest(per_vessel):
    """The least distance between the centres of any two vessels at the same instant, m."""
    best = math.inf
    ids = sorted(per_vessel)
    for n, i in enumerate(ids):
        for j in ids[n + 1 :]:
            for a, b in zip(per_vessel[i], per_vessel[j]):
                if a[0] == b[0]:
                    best = min(best, math.hypot(a[1] - b[1], a[2] - b[2]))
    return best


def method_and_map(path):
    """(method, map) of a suite log named <map>-<index>.<method>.csv."""
    parts = os.path.basename(path)[: -len(".csv")].split(".")
    return (parts[1] if len(parts) > 1 else "?"), parts[0].rsplit("-", 1)[0]


def vessels(path):
    """The log's states per vessel id: (t, x, y, vx, vy, heading)."""
    out = collections.defaultdict(list)
    with open(path, newline="") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            try:
                out[int(row["vessel_id"])].append(
                    tuple(float(row[k]) for k in ("timestamp", "x", "y", "vx", "vy", "heading"))
                )
            except (KeyError, TypeError, ValueError) as e:
                sys.exit(f"{path}: line {line}: not a trajectory log row ({e})")
    if not out:
        sys.exit(f"{path}: no rows")
    return out


def stats(states):
    """(slow s, astern s, heading change deg) of one vessel's states."""
    dt = states[1][0] - states[0][0] if len(states) > 1 else 0.1
    slow = astern = 0
    for _, _, _, vx, vy, h in states:
        speed = math.hypot(vx, vy)
        slow += speed < 0.4
        astern += speed > 0.1 and vx * math.cos(h) + vy * math.sin(h) < -0.05
    turned = sum(
        abs((b[5] - a[5] + math.pi) % (2 * math.pi) - math.pi) for a, b in zip(states, states[1:])
    )
    return slow * dt, astern * dt, math.degrees(turned)


def main(argv):
    if argv[:1] == ["--closest"]:
        per_method = collections.defaultdict(list)
        for path in argv[1:]:
            per_method[method_and_map(path)[0]].append(closest(vessels(path)))
        if not per_method:
            sys.exit(__doc__)
        for method, v in sorted(per_method.items()):
            v.sort()
            n = len(v)
            print(
                f"{method}: {n} episodes, closest centre distance median {v[n // 2]:.1f} m, "
                f"10 % {v[n // 10]:.1f} m, lowest {v[0]:.1f} m; under 6 m in {sum(x < 6 for x in v)}"
            )
        return
    summary = None
    if len(argv) >= 2 and argv[0] == "--summary":
        try:
            summary = float(argv[1])
        except ValueError:
            sys.exit(f"--summary takes seconds, got {argv[1]!r}")
        argv = argv[2:]
    if not argv:
        sys.exit(__doc__)
    counts = collections.defaultdict(lambda: [0, 0])
    for path in argv:
        per = {i: stats(s) for i, s in sorted(vessels(path).items())}
        if summary is None:
            cells = " | ".join(
                f"v{i} slow {s:.0f} s, astern {a:.0f} s, turned {t:.0f} deg"
                for i, (s, a, t) in per.items()
            )
            print(f"{os.path.basename(path)}: {cells}")
        else:
            c = counts[method_and_map(path)]
            c[0] += max(a for _, a, _ in per.values()) >= summary
            c[1] += 1
    for (method, map_name), (k, n) in sorted(counts.items()):
        print(f"{method} {map_name}: {k} of {n} episodes with a vessel astern >= {summary:g} s")


if __name__ == "__main__":
    main(sys.argv[1:])
