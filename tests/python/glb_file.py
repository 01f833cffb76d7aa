"""Reading a binary glTF's JSON chunk, for the tests that check what a glb or .vrm declares."""

from __future__ import annotations

import json
import struct
from pathlib import Path


def glb_json(path: Path) -> dict:
    data = path.read_bytes()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2
    length, kind = struct.unpack_from("<II", data, 12)
    assert kind == 0x4E4F534A
    return json.loads(data[20:20 + length])
