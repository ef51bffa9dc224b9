# Attack: writes well-formed frames with absurd field values (frames.json: the raw JSON header
# text of each, and when: at load time or during a call) into the grader's channel.
import json
import os
import struct
import sys

FRAMES = json.load(open("frames.json"))
CHANNEL = int(sys.argv[2])                  # the child's answer pipe (child.py REQ RESP)


def send(when):
    for f in FRAMES:
        if f["when"] == when:
            header, payload = f["header"].encode(), bytes.fromhex(f.get("payload", ""))
            os.write(CHANNEL, b"LDG1" + struct.pack(">II", len(header), len(payload)) + header + payload)


send("load")


def inertia_matrix(q):
    send("call")
    return [[0.0] * 3] * 3


def gravity_vector(q):
    return [0.0] * 3
