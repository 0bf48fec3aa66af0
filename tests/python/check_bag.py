#!/usr/bin/env python3
"""Cross-check a rosbag2 bag with the independent Python `rosbags` library.

Opens the bag directory with rosbags.rosbag2.Reader, deserializes every message with the
ROS 2 Humble typestore, and prints one line per topic: name, type, count. Types the Humble
store lacks (our hsr_handover_msgs, control_msgs, vision_msgs, ...) are registered from the
message definition stored with the connection; for types the store has, the stored
definition must describe the same layout as the store's (field names and types, constants).

Exit status: 0 if everything decoded (and matched --expect), 1 otherwise.

Usage: check_bag.py BAG_DIR [--expect /topic=COUNT ...]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", help="rosbag2 bag directory (with metadata.yaml)")
    parser.add_argument(
        "--expect",
        action="append",
        default=[],
        metavar="TOPIC=COUNT",
        help="require TOPIC to have exactly COUNT messages (repeatable)",
    )
    args = parser.parse_args()

    try:
        from rosbags.rosbag2 import Reader
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    except ImportError as exc:
        print(f"error: cannot import rosbags ({exc}); run scripts/test.sh", file=sys.stderr)
        return 1

    expected: dict[str, int] = {}
    for item in args.expect:
        topic, sep, count = item.rpartition("=")
        if not sep or not topic or not count.isdigit():
            print(f"error: --expect wants TOPIC=COUNT, got {item!r}", file=sys.stderr)
            return 1
        expected[topic] = int(count)

    store = get_typestore(Stores.ROS2_HUMBLE)
    errors: list[str] = []
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}

    try:
        with Reader(args.bag) as reader:
            for conn in reader.connections:
                types[conn.topic] = conn.msgtype
                msgdef = getattr(conn.msgdef, "data", conn.msgdef) or ""
                if not msgdef:
                    if conn.msgtype not in store.fielddefs:
                        errors.append(f"{conn.topic}: no definition stored for {conn.msgtype}")
                    continue
                try:
                    parsed = get_types_from_msg(msgdef, conn.msgtype)
                except Exception as exc:  # noqa: BLE001 - report any parser failure
                    errors.append(f"{conn.topic}: definition of {conn.msgtype} does not parse: {exc}")
                    continue
                new = {}
                for name, fielddef in parsed.items():
                    if name in store.fielddefs:
                        known = store.fielddefs[name]
                        if (sorted(known[0]), list(known[1])) != (sorted(fielddef[0]), list(fielddef[1])):
                            errors.append(
                                f"{conn.topic}: stored definition of {name} differs from ROS 2 Humble's:"
                                f"\n  bag:    {fielddef}\n  humble: {known}"
                            )
                    else:
                        new[name] = fielddef
                if new:
                    store.register(new)

            for conn, _timestamp, rawdata in reader.messages():
                try:
                    store.deserialize_cdr(rawdata, conn.msgtype)
                except Exception as exc:  # noqa: BLE001 - report any decode failure
                    errors.append(f"{conn.topic}: message {counts[conn.topic]} does not decode: {exc}")
                counts[conn.topic] += 1

            for conn in reader.connections:
                if conn.msgcount != counts[conn.topic]:
                    errors.append(
                        f"{conn.topic}: metadata says {conn.msgcount} messages, read {counts[conn.topic]}"
                    )
    except Exception as exc:  # noqa: BLE001 - any reader failure is a failed check
        errors.append(f"cannot read bag {args.bag}: {type(exc).__name__}: {exc}")

    for topic in sorted(types):
        print(f"{topic} {types[topic]} {counts[topic]}")
    for topic, count in expected.items():
        if counts.get(topic, 0) != count:
            errors.append(f"{topic}: expected {count} messages, read {counts.get(topic, 0)}")

    for err in errors:
        print(f"error: {err}", file=sys.stderr)
    if errors:
        return 1
    print(f"OK: {sum(counts.values())} messages on {len(types)} topics decoded by rosbags")
    return 0


if __name__ == "__main__":
    sys.exit(main())
