"""Checks gracht's CDR bytes against rosbags (an independent ROS 2 serializer).

Usage: check_cdr.py SAMPLES.json — a list of {"type": "nav_msgs/msg/Odometry", "value": {...},
"cdr": "hex"} written by crates/ros/tests/cdr.rs. For each: rosbags decodes gracht's bytes, the
decoded message must equal the value field by field, and rosbags' own serialization of it must
be byte-identical to gracht's. Prints one line per type; exits 1 on any difference."""

import json
import sys

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def plain(v):
    if isinstance(v, np.ndarray):
        return [plain(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if hasattr(v, "__dataclass_fields__"):
        # Fields only: a message's constants (ARROW, OK, ...) are upper case.
        return {
            k: plain(getattr(v, k))
            for k in v.__dataclass_fields__
            if k != "__msgtype__" and not k.isupper()
        }
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def same(a, b, path):
    if isinstance(a, dict):
        keys = set(a) | set(b)
        for k in keys:
            if k not in a or k not in b:
                return f"{path}.{k}: missing on one side"
            d = same(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} against {len(b)} elements"
        for i, (x, y) in enumerate(zip(a, b)):
            d = same(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, bool) or isinstance(b, bool):
        return None if bool(a) == bool(b) else f"{path}: {a} against {b}"
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        # float32 fields round-trip through single precision.
        return None if abs(a - b) <= 1e-6 * max(1.0, abs(b)) else f"{path}: {a} against {b}"
    return None if a == b else f"{path}: {a!r} against {b!r}"


def main():
    samples = json.load(open(sys.argv[1]))
    thrusts_msg = samples[0].get("thrusts_msg")
    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(thrusts_msg, "gracht_msgs/msg/Thrusts"))
    failed = False
    for s in samples:
        t, ours = s["type"], bytes.fromhex(s["cdr"])
        msg = ts.deserialize_cdr(ours, t)
        diff = same(plain(msg), s["value"], t)
        theirs = ts.serialize_cdr(msg, t)
        if diff:
            print(f"FAIL {t}: decoded differs: {diff}")
            failed = True
        elif bytes(theirs) != ours:
            print(f"FAIL {t}: {len(ours)} bytes from gracht, {len(theirs)} from rosbags")
            print(f"  gracht  {ours.hex()}")
            print(f"  rosbags {bytes(theirs).hex()}")
            failed = True
        else:
            print(f"ok {t}: {len(ours)} bytes identical")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
