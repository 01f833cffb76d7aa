"""A small reader for the .glb files that slicerig writes.

It reads just what the add-on needs (the skinned mesh's positions, indices and skin
weights, the skin's joint names, the material colour) into numpy arrays. It does not
depend on bpy, so it can be used outside Blender as well.
"""

from __future__ import annotations

import json
import struct

import numpy as np

_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942

_COMPONENTS = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

MODE_POINTS = 0
MODE_TRIANGLES = 4


class GlbError(ValueError):
    """The file is not a glb this reader understands."""


class Glb:
    """A parsed .glb: `doc` is the JSON part, `bin` the binary chunk."""

    def __init__(self, path: str):
        with open(path, "rb") as fh:
            data = fh.read()
        if len(data) < 20 or data[:4] != _MAGIC:
            raise GlbError(f"{path}: not a binary glTF (.glb) file")
        version, length = struct.unpack_from("<II", data, 4)
        if version != 2:
            raise GlbError(f"{path}: glTF version {version}, expected 2")
        self.doc = None
        self.bin = b""
        at = 12
        end = min(length, len(data))
        while at + 8 <= end:
            size, kind = struct.unpack_from("<II", data, at)
            chunk = data[at + 8 : at + 8 + size]
            if kind == _CHUNK_JSON and self.doc is None:
                self.doc = json.loads(chunk.decode("utf-8"))
            elif kind == _CHUNK_BIN and not self.bin:
                self.bin = chunk
            at += 8 + size
        if self.doc is None:
            raise GlbError(f"{path}: no JSON chunk")

    def accessor(self, index: int) -> np.ndarray:
        """Accessor `index` as a (count, width) array (float32 when normalized)."""
        acc = self.doc["accessors"][index]
        if "sparse" in acc:
            raise GlbError("sparse accessors are not supported")
        dtype = np.dtype(_COMPONENTS[acc["componentType"]]).newbyteorder("<")
        width = _WIDTH[acc["type"]]
        count = acc["count"]
        if "bufferView" not in acc:
            out = np.zeros((count, width), dtype)
        else:
            view = self.doc["bufferViews"][acc["bufferView"]]
            if view.get("buffer", 0) != 0:
                raise GlbError("only the glb's own binary buffer is supported")
            start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
            item = dtype.itemsize * width
            stride = view.get("byteStride") or item
            raw = np.frombuffer(self.bin, np.uint8, count=max(0, (count - 1) * stride + item), offset=start)
            if stride == item:
                out = raw.view(dtype).reshape(count, width)
            else:
                rows = np.lib.stride_tricks.as_strided(raw, (count, item), (stride, 1))
                out = np.ascontiguousarray(rows).view(dtype).reshape(count, width)
        if acc.get("normalized") and dtype.kind in "ui":
            out = out.astype(np.float32) / float(np.iinfo(dtype).max)
        return out

    def node_names(self) -> list[str]:
        return [n.get("name", f"node{i}") for i, n in enumerate(self.doc.get("nodes", []))]


class SkinnedMesh:
    """The one skinned primitive of a slicerig glb."""

    def __init__(self, glb: Glb):
        doc = glb.doc
        prims = [p for m in doc.get("meshes", []) for p in m.get("primitives", [])]
        if not prims:
            raise GlbError("the glb holds no mesh")
        prim = prims[0]
        attrs = prim["attributes"]
        self.name = doc["meshes"][0].get("name", "")
        self.mode = prim.get("mode", MODE_TRIANGLES)
        self.positions = glb.accessor(attrs["POSITION"]).astype(np.float64)
        n = len(self.positions)
        if "indices" in prim:
            self.indices = glb.accessor(prim["indices"]).reshape(-1).astype(np.int64)
        else:
            self.indices = np.arange(n, dtype=np.int64)
        if self.mode == MODE_TRIANGLES:
            self.triangles = self.indices.reshape(-1, 3)
        elif self.mode == MODE_POINTS:
            self.triangles = np.zeros((0, 3), np.int64)
        else:
            raise GlbError(f"primitive mode {self.mode} is not supported (triangles or points only)")

        skins = doc.get("skins", [])
        if not skins:
            raise GlbError("the glb has no skin")
        names = glb.node_names()
        self.joint_names = [names[j] for j in skins[0]["joints"]]

        # Every JOINTS_n/WEIGHTS_n pair, stacked side by side: (n, 4 * sets).
        joints, weights = [], []
        k = 0
        while f"JOINTS_{k}" in attrs and f"WEIGHTS_{k}" in attrs:
            joints.append(glb.accessor(attrs[f"JOINTS_{k}"]).astype(np.int64))
            weights.append(glb.accessor(attrs[f"WEIGHTS_{k}"]).astype(np.float32))
            k += 1
        if not joints:
            raise GlbError("the mesh has no JOINTS_0/WEIGHTS_0 skin weights")
        self.joints = np.concatenate(joints, axis=1)
        self.weights = np.concatenate(weights, axis=1)
        if len(self.joints) != n or len(self.weights) != n:
            raise GlbError("skin weights do not match the vertex count")

        self.base_color = (0.8, 0.8, 0.8, 1.0)
        mats = doc.get("materials", [])
        mat_index = prim.get("material")
        if mat_index is not None and mat_index < len(mats):
            pbr = mats[mat_index].get("pbrMetallicRoughness", {})
            self.base_color = tuple(pbr.get("baseColorFactor", self.base_color))

    def groups(self):
        """(joint name, vertex indices, weights) for every joint with any weight."""
        for j, name in enumerate(self.joint_names):
            mask = (self.joints == j) & (self.weights > 0.0)
            rows = np.nonzero(mask.any(axis=1))[0]
            if len(rows) == 0:
                yield name, rows, np.zeros(0, np.float32)
                continue
            w = np.where(mask[rows], self.weights[rows], 0.0).sum(axis=1)
            yield name, rows, w.astype(np.float32)


def first_animation(glb: Glb):
    """The glb's first animation as plain arrays, or None: {"name", "times",
    "tracks": {node name: {"rotation": (n, 4) xyzw, "translation": (n, 3)}},
    "rest": {node name: (rotation xyzw, translation)}}."""
    animations = glb.doc.get("animations") or []
    if not animations:
        return None
    anim = animations[0]
    names = glb.node_names()
    nodes = glb.doc.get("nodes", [])
    tracks: dict = {}
    times = None
    for channel in anim.get("channels", []):
        target = channel.get("target", {})
        path = target.get("path")
        if path not in ("rotation", "translation") or "node" not in target:
            continue
        sampler = anim["samplers"][channel["sampler"]]
        times = glb.accessor(sampler["input"])[:, 0]
        tracks.setdefault(names[target["node"]], {})[path] = glb.accessor(sampler["output"])
    rest = {
        names[i]: (np.array(n.get("rotation", [0.0, 0.0, 0.0, 1.0])), np.array(n.get("translation", [0.0, 0.0, 0.0])))
        for i, n in enumerate(nodes)
        if names[i] in tracks
    }
    if times is None:
        return None
    return {"name": anim.get("name", "motion"), "times": times, "tracks": tracks, "rest": rest}
