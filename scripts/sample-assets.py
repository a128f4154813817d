#!/usr/bin/env python3
"""Makes the sample scenes' own inputs, so that every sample renders from a bare clone:

- samples/scenes/assets/sky.hdr: a 128 x 64 equirectangular Radiance RGBE environment
  (flat scanlines): a blue sky brightening toward the zenith, a warm sun glow, a brown
  ground; smooth, so every ambient model fits it well.
- samples/scenes/assets/box.gltf: a unit cube (edges of 1, centred), 24 vertices with flat
  normals, 36 indices, one material; the buffer embedded as a data URI.

Deterministic: running it again rewrites the same bytes. Usage: scripts/sample-assets.py
"""
import base64
import json
import math
import os
import struct

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "samples", "scenes", "assets")


def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes([0, 0, 0, 0])
    e = math.frexp(m)[1]
    scale = math.ldexp(1.0, -e) * 256.0
    return bytes([min(255, int(r * scale)), min(255, int(g * scale)), min(255, int(b * scale)), e + 128])


def sky(w=128, h=64):
    sun = (0.5, 0.6, 0.62)
    n = math.sqrt(sum(c * c for c in sun))
    sun = tuple(c / n for c in sun)
    rows = []
    for j in range(h):
        theta = math.pi * (j + 0.5) / h  # from the zenith (+Y)
        row = bytearray()
        for i in range(w):
            phi = 2 * math.pi * (i + 0.5) / w
            d = (math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi))
            up = d[1]
            if up > 0:
                t = up ** 0.5
                c = [0.35 + 0.15 * (1 - t), 0.45 + 0.1 * (1 - t), 0.8]
            else:
                c = [0.22, 0.16, 0.1]
            glow = max(0.0, sum(a * b for a, b in zip(d, sun))) ** 16
            c = [c[0] + 3.0 * glow, c[1] + 2.6 * glow, c[2] + 2.0 * glow]
            px = rgbe(*c)
            if px[0] == 1 and px[1] == 1 and px[2] == 1:  # never an old-RLE repeat marker
                px = bytes([2, px[1], px[2], px[3]])
            row += px
        rows.append(bytes(row))
    header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (h, w)
    return header + b"".join(rows)


def box():
    faces = [
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        ((-1, 0, 0), (0, 1, 0), (0, 0, -1)),
        ((0, 1, 0), (0, 0, 1), (1, 0, 0)),
        ((0, -1, 0), (0, 0, -1), (1, 0, 0)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    pos, nor, idx = [], [], []
    for n, u, v in faces:
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append(tuple(0.5 * (n[k] + su * u[k] + sv * v[k]) for k in range(3)))
            nor.append(n)
        # Counter-clockwise seen from outside: u x v = n for these faces.
        cross = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
        if cross == n:
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
        else:
            idx += [base, base + 2, base + 1, base, base + 3, base + 2]
    data = b"".join(struct.pack("<3f", *p) for p in pos)
    data += b"".join(struct.pack("<3f", *n) for n in nor)
    data += b"".join(struct.pack("<H", i) for i in idx)
    nbytes = 12 * len(pos)
    doc = {
        "asset": {"version": "2.0", "generator": "ambit scripts/sample-assets.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "box"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.55, 0.35, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": [-0.5] * 3, "max": [0.5] * 3},
            {"bufferView": 1, "componentType": 5126, "count": len(nor), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": nbytes, "target": 34962},
            {"buffer": 0, "byteOffset": nbytes, "byteLength": nbytes, "target": 34962},
            {"buffer": 0, "byteOffset": 2 * nbytes, "byteLength": 2 * len(idx), "target": 34963},
        ],
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    }
    return (json.dumps(doc, indent=1) + "\n").encode()


if __name__ == "__main__":
    os.makedirs(HERE, exist_ok=True)
    for name, content in (("sky.hdr", sky()), ("box.gltf", box())):
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(content)
        print("wrote", os.path.normpath(os.path.join(HERE, name)))
