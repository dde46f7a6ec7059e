"""What a glTF / GLB file's animations are, read from the file itself (bpy-free, numpy only).

glTF keeps key times in seconds and no frame rate; Blender's importer turns seconds into frames at
the scene's rate. A clip's own rate is the one its key times are whole frames of: the reciprocal of
the smallest step between its keys (1/60 s keys: 60 fps). Importing at that rate puts every key on
a frame; importing at the scene's rate by accident would put them between frames.
"""

import json
import os
import struct

import numpy as np

from .errors import MimicError

_GLB_MAGIC = 0x46546C67  # "glTF"
_JSON, _BIN = 0x4E4F534A, 0x004E4942
_COMPONENT = {5126: np.float32}  # animation inputs are floats (glTF 2.0 §3.11)


def _read(path):
    """(document dict, binary chunk bytes or None)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as err:
        raise MimicError(f"{path}: cannot read ({err.strerror})") from None
    if len(data) >= 12 and struct.unpack_from("<I", data, 0)[0] == _GLB_MAGIC:
        offset, doc, binary = 12, None, None
        while offset + 8 <= len(data):
            length, kind = struct.unpack_from("<II", data, offset)
            chunk = data[offset + 8: offset + 8 + length]
            if kind == _JSON:
                doc = chunk
            elif kind == _BIN and binary is None:
                binary = chunk
            offset += 8 + length
        if doc is None:
            raise MimicError(f"{path}: a GLB without its JSON chunk")
    else:
        doc, binary = data, None
    try:
        return json.loads(doc.decode("utf-8")), binary
    except (UnicodeDecodeError, ValueError) as err:
        raise MimicError(f"{path}: not a glTF file ({err})") from None


def _buffer(path, doc, binary, index, cache):
    if index in cache:
        return cache[index]
    buf = doc["buffers"][index]
    uri = buf.get("uri")
    if uri is None:
        data = binary
    elif uri.startswith("data:"):
        import base64
        data = base64.b64decode(uri.split(",", 1)[1])
    else:
        from urllib.parse import unquote
        try:
            with open(os.path.join(os.path.dirname(path), unquote(uri)), "rb") as f:
                data = f.read()
        except OSError as err:
            raise MimicError(f"{path}: its buffer {uri} cannot be read ({err.strerror})") from None
    cache[index] = data
    return data


def _times(path, doc, binary, accessor_index, cache):
    acc = doc["accessors"][accessor_index]
    if acc.get("componentType") not in _COMPONENT or acc.get("type") != "SCALAR" or "bufferView" not in acc:
        raise MimicError(f"{path}: animation key times in accessor {accessor_index} are not plain floats")
    view = doc["bufferViews"][acc["bufferView"]]
    data = _buffer(path, doc, binary, view["buffer"], cache)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", 4)
    raw = np.frombuffer(data, dtype=np.uint8, count=stride * (acc["count"] - 1) + 4, offset=start)
    return np.ndarray((acc["count"],), dtype="<f4", buffer=raw.tobytes(), strides=(stride,)).astype(np.float64)


def frame_rate(times):
    """The rate (fps) whose frames the key times are: 1 / the smallest step between distinct keys,
    a whole number when within a thousandth of one. None for a single pose (one key time)."""
    t = np.unique(np.round(np.asarray(times, dtype=np.float64), 6))
    if len(t) < 2:
        return None
    fps = 1.0 / float(np.min(np.diff(t)))
    whole = round(fps)
    return float(whole) if whole > 0 and abs(fps - whole) <= 1e-3 * whole else fps


def animations(path):
    """[(name, fps or None)] of the file's animations, in the file's order. Unnamed ones are
    "animation_<index>", as Blender's importer names them."""
    doc, binary = _read(path)
    out, cache = [], {}
    for i, anim in enumerate(doc.get("animations", [])):
        inputs = {s["input"] for s in anim.get("samplers", [])}
        times = np.concatenate([_times(path, doc, binary, k, cache) for k in sorted(inputs)]) if inputs else []
        out.append((anim.get("name") or f"animation_{i}", frame_rate(times)))
    return out
