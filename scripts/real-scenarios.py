#!/usr/bin/env python3
"""Writes scenarios/real/*.toml: two autonomous vessels among every boat of the real recording
(development split, ../shared/data/amsterdam-real-dev) that is tracked at the scenario's start
time, each replayed from where it was then. Needs pyarrow. Run from the repository root:

    python3 scripts/real-scenarios.py

Boats moored side by side may overlap (the scenario loader allows traffic to overlap traffic);
a boat whose hull (the preset's 4 m x 2 m, with a 1 m margin) would overlap an autonomous
vessel's start is left out, and named in the file's comments.
"""
import math
import pathlib
import pyarrow.parquet as pq

DATA = pathlib.Path("../shared/data/amsterdam-real-dev")
REL = "../../../shared/data/amsterdam-real-dev"  # from scenarios/real/
OUT = pathlib.Path("scenarios/real")
# Start times (s into the recording) and the two autonomous vessels of each direction:
# east along the fairway and from the southern arm to the north-west, or the reverse.
TIMES = [150, 750, 1350, 2100]
ROUTES = {
    "east": [((40.0, 160.0), 0.0, (300.0, 165.0)), ((430.0, 25.0), 115.0, (150.0, 172.0))],
    "west": [((300.0, 165.0), 180.0, (40.0, 160.0)), ((150.0, 172.0), -35.0, (430.0, 25.0))],
}
CLEAR_M = 4.0 / 2 + 4.0 / 2 + 1.0  # centre distance below which a boat could touch a start

t = pq.read_table(DATA / "trajectories.parquet").to_pydict()
tracks = {}
for i in range(len(t["timestamp"])):
    tracks.setdefault(t["vessel_id"][i], []).append((t["timestamp"][i], t["x"][i], t["y"][i]))
for v in tracks.values():
    v.sort()

OUT.mkdir(parents=True, exist_ok=True)
for T in TIMES:
    for direction, autos in ROUTES.items():
        lines = [
            f"# Real recorded traffic from t = {T} s (development split) around two autonomous",
            f"# vessels sailing {direction} (fairway, and the southern arm). Written by",
            "# scripts/real-scenarios.py; the data stay in ../shared (never copied here).",
            f'map = "{REL}/map.yaml"',
            "",
        ]
        for (start, heading, goal) in autos:
            lines += [
                "[[vessels]]",
                f"start = [{start[0]}, {start[1]}]",
                f"heading_deg = {heading}",
                f"goal = [{goal[0]}, {goal[1]}]",
                "",
            ]
        left_out = []
        for vid, rows in sorted(tracks.items()):
            first = rows[0][0]
            at = [r for r in rows if abs(r[0] - T) < 0.5]
            # Alive at T and still tracked 10 s later.
            if not at or rows[-1][0] < T + 10:
                continue
            _, x, y = at[0]
            if any(math.hypot(x - s[0], y - s[1]) < CLEAR_M for (s, _, _) in autos):
                left_out.append(vid)
                continue
            lines += [
                "[[vessels]]",
                'kind = "replay"',
                f'track = "{REL}/trajectories.parquet"',
                f"track_vessel = {vid}",
                f"track_start_s = {T - first:.1f}",
                "",
            ]
        if left_out:
            lines.insert(3, f"# Left out (on an autonomous start): recorded vessels {left_out}.")
        (OUT / f"t{T:04d}-{direction}.toml").write_text("\n".join(lines))
        print(OUT / f"t{T:04d}-{direction}.toml", sum(1 for l in lines if l.startswith("kind")), "boats")
