"""A canal crossing planned from Python without gracht's simulator — the Rust example
`canal_crossing` (crates/autopilot/examples) line for line: the boat's own loop integrates its
dynamics, a tracked boat comes down the crossing canal and never gives way, and the autopilot is
told only what a boat would know.

    python examples/python/plan_crossing.py            # K = 4500, as the README's encounter
    python examples/python/plan_crossing.py 512        # a smaller K

Prints when the boat arrived, the closest gap between the two hulls, and the time per step as
the planner reports it (`step_ms`, inside Rust) against the Python call's wall time.
"""

import sys
import time

import numpy as np

import gracht


def sail(samples=4500, max_s=120.0, threads=None):
    m = gracht.Map("prinsengracht")
    pilot = gracht.Autopilot(m, method="ia-mppi-cvm", n_samples=samples, n_threads=threads)
    # West arm to east arm, through the junction.
    own = np.array([9.7, 38.6, -0.2, 0.0, 0.0, 0.0])
    pilot.set_goal((own[0], own[1]), (66.1, 29.4))
    # Down the north arm at 1.2 m/s, through the bridge arch, across the ego's way.
    other = np.array([38.0, 62.0, -np.pi / 2, 0.0, -1.2, 0.0])
    inside, wall, gap, t = [], [], np.inf, 0.0
    arrived = None
    while t <= max_s:
        seen = other[None, :] if other[1] > 0 else None
        t0 = time.perf_counter()
        c = pilot.step(t, own, seen, [1] if seen is not None else None)
        wall.append((time.perf_counter() - t0) * 1e3)
        inside.append(c["step_ms"])
        if c["failure"]:
            raise RuntimeError(f"planner failed at {t:.1f} s: {c['failure']}")
        if c["arrived"]:
            arrived = t
            break
        own = gracht.vessel_step(own, c["thrust"], 0.1)
        other[1] += other[4] * 0.1
        gap = min(gap, float(np.hypot(own[0] - other[0], own[1] - other[1])))
        t = round(t + 0.1, 10)
    return arrived, gap, np.array(inside), np.array(wall)


def main():
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 4500
    arrived, gap, inside, wall = sail(samples)
    print(f"arrived after {arrived:.1f} s; closest centre distance {gap:.2f} m")
    print(
        f"{len(wall)} steps: {np.median(inside):.2f} ms median inside the planner, "
        f"{np.median(wall):.2f} ms median per Python call "
        f"({100 * (np.median(wall) / np.median(inside) - 1):+.1f} %)"
    )


if __name__ == "__main__":
    main()
