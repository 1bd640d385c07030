#!/usr/bin/env python3
"""A live stream in facewarp's OSC address space (docs/MOCAP.md, "Live streams"), from Python with
pyliblo (Debian's python3-liblo): three markers moving on circles, one bundle per frame.

    /usr/bin/python3 tools/osc_sender_example.py PORT [--frames N] [--rate HZ] [--host HOST]

Capture software's own bridge would send its markers the same way."""
import argparse
import math
import os
import time

import liblo


def send_frame(target, number, seconds, rate, units, session, markers):
    """One frame: the header, then one message per measured marker (name, x, y, z as floats)."""
    bundle = liblo.Bundle()
    bundle.add(liblo.Message("/facewarp/frame", ("i", number), ("d", seconds), ("d", rate), ("s", units),
                             ("i", session), ("i", len(markers))))
    for name, (x, y, z) in markers.items():
        bundle.add(liblo.Message("/facewarp/marker", ("s", name), ("f", x), ("f", y), ("f", z)))
    liblo.send(target, bundle)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("port", type=int)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--rate", type=float, default=60.0)
    args = parser.parse_args()
    target = liblo.Address(args.host, args.port)
    session = os.getpid()
    start = time.monotonic()
    for f in range(args.frames):
        time.sleep(max(0.0, start + f / args.rate - time.monotonic()))
        angle = 0.1 * f
        markers = {"chin": (math.cos(angle), -8.0 + math.sin(angle), 10.0),
                   "nose_tip": (0.0, 0.5 * math.sin(angle), 12.0),
                   "brow_L": (3.0, 4.0 + 0.25 * math.cos(angle), 9.0)}
        send_frame(target, 1 + f, f / args.rate, args.rate, "cm", session, markers)


if __name__ == "__main__":
    main()
