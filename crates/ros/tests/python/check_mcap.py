"""Reads an MCAP file of `gracht export mcap` with the `mcap` reader and `rosbags`, and checks
it against the run's trajectory.csv: the topics and schema names, the message counts, and that
every decoded odometry pose equals its row of the trajectory.

Usage: check_mcap.py RUN.mcap TRAJECTORY.csv — prints a JSON summary; exits 1 on a failure."""

import csv
import json
import math
import sys
from collections import Counter, defaultdict

from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore


def main():
    path, trajectory = sys.argv[1], sys.argv[2]
    ts = get_typestore(Stores.ROS2_JAZZY)
    rows = defaultdict(dict)
    for row in csv.DictReader(open(trajectory)):
        rows[int(row["vessel_id"])][round(float(row["timestamp"]), 6)] = row
    counts, schemas, encodings = Counter(), {}, {}
    failures, checked = [], 0
    grid = log = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            topic = channel.topic
            counts[topic] += 1
            schemas[topic] = (schema.name, schema.encoding)
            encodings[topic] = channel.message_encoding
            if topic.endswith("/odometry/filtered"):
                vessel = int(topic.split("/")[1].removeprefix("vessel"))
                o = ts.deserialize_cdr(message.data, "nav_msgs/msg/Odometry")
                t = round(o.header.stamp.sec + o.header.stamp.nanosec * 1e-9, 6)
                if abs(message.log_time * 1e-9 - t) > 1e-6:
                    failures.append(f"{topic}: log time {message.log_time} against stamp {t}")
                row = rows[vessel].get(t)
                if row is None:
                    failures.append(f"{topic}: no row of vessel {vessel} at {t}")
                    continue
                q = o.pose.pose.orientation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
                dh = (yaw - float(row["heading"]) + math.pi) % (2 * math.pi) - math.pi
                p = o.pose.pose.position
                if abs(p.x - float(row["x"])) > 1e-9 or abs(p.y - float(row["y"])) > 1e-9 or abs(dh) > 1e-9:
                    failures.append(f"{topic} at {t}: pose differs from trajectory.csv")
                checked += 1
            elif topic == "/map":
                grid = json.loads(message.data)
            elif topic == "/log":
                log = json.loads(message.data)
            elif encodings[topic] == "json":
                json.loads(message.data)
            elif topic.endswith("/plan"):
                ts.deserialize_cdr(message.data, "nav_msgs/msg/Path")
    n_rows = sum(len(v) for v in rows.values())
    for vessel, vrows in rows.items():
        topic = f"/vessel{vessel}/odometry/filtered"
        if counts[topic] != len(vrows):
            failures.append(f"{topic}: {counts[topic]} messages for {len(vrows)} rows")
        if schemas.get(topic) != ("nav_msgs/msg/Odometry", "ros2msg") or encodings.get(topic) != "cdr":
            failures.append(f"{topic}: schema {schemas.get(topic)}, encoding {encodings.get(topic)}")
    expected = {
        "/scene": "foxglove.SceneUpdate",
        "/tf": "foxglove.FrameTransforms",
        "/map": "foxglove.Grid",
        "/log": "foxglove.Log",
    }
    for topic, name in expected.items():
        if schemas.get(topic) != (name, "jsonschema") or encodings.get(topic) != "json":
            failures.append(f"{topic}: schema {schemas.get(topic)}, encoding {encodings.get(topic)}")
    frames = len({t for v in rows.values() for t in v})
    for topic in ("/scene", "/tf"):
        if counts[topic] != frames:
            failures.append(f"{topic}: {counts[topic]} messages for {frames} frames")
    if grid is None or grid["column_count"] * grid["cell_size"]["x"] <= 0:
        failures.append("no usable /map grid")
    if log is None or not log["message"]:
        failures.append("no /log message")
    summary = {
        "rows": n_rows,
        "odometry_checked": checked,
        "topics": dict(sorted(counts.items())),
        "failures": failures[:20],
    }
    print(json.dumps(summary))
    sys.exit(1 if failures or checked != n_rows else 0)


if __name__ == "__main__":
    main()
