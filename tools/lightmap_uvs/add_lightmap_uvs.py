#!/usr/bin/env python3
"""add_lightmap_uvs.py: gives every triangle primitive of a glTF a lightmap UV set, TEXCOORD_1, unwrapped and packed
by xatlas (PyPI `xatlas`, bindings of jpcy/xatlas), so that `prtbake bake --lightmap SIZE` can bake it.

    tools/lightmap_uvs/run.sh IN.gltf|IN.glb OUT.glb [--resolution 512] [--padding 2] [--replace]

Each primitive gets its own atlas (prtbake bakes one lightmap per instance): xatlas cuts it into charts, packs them
without overlap into one square of `--resolution` texels with `--padding` texels between charts (choose them as
the --lightmap size and at least its --lightmap-padding), and splits vertices along chart seams. Every attribute of
the primitive (POSITION, NORMAL, TEXCOORD_0, COLOR_0, TANGENT, JOINTS/WEIGHTS, morph targets) is carried over to
the split vertices with its own type; the indices become unsigned int. A TEXCOORD_0 is added when there is none
(glTF wants TEXCOORD_n continuous): a copy of the new TEXCOORD_1. The output is one self-contained .glb (buffers
and images embedded); everything else in the file is kept. An existing TEXCOORD_1 is an error unless --replace.
Draco- or meshopt-compressed primitives are refused (decompress them first). Exit status 0, 1 on bad input.
"""
import argparse
import warnings
import struct
import sys

import numpy as np
import pygltflib
import xatlas

warnings.filterwarnings("ignore", category=UserWarning, module="pygltflib")  # its notes on converted buffers

COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}


class InputError(Exception):
    pass


def read_accessor(gltf, blob, index):
    """The accessor's elements as an (count, components) array of its own component type (sparse applied)."""
    acc = gltf.accessors[index]
    comps = COMPONENTS[acc.type]
    dtype = np.dtype(DTYPES[acc.componentType]).newbyteorder("<")
    out = np.zeros((acc.count, comps), dtype=dtype)
    if acc.bufferView is not None:
        view = gltf.bufferViews[acc.bufferView]
        if view.buffer != 0:
            raise InputError(f"accessors[{index}]: not in the file's one buffer")
        elem = dtype.itemsize * comps
        stride = view.byteStride or elem
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        if start + stride * (acc.count - 1) + elem > (view.byteOffset or 0) + view.byteLength:
            raise InputError(f"accessors[{index}]: runs past its bufferView")
        raw = np.frombuffer(blob, dtype=np.uint8, count=stride * (acc.count - 1) + elem if acc.count else 0, offset=start)
        rows = np.lib.stride_tricks.as_strided(raw, shape=(acc.count, elem), strides=(stride, 1)) if acc.count else raw
        out[:] = np.frombuffer(np.ascontiguousarray(rows).tobytes(), dtype=dtype).reshape(acc.count, comps)
    if acc.sparse is not None:
        s = acc.sparse
        iv = gltf.bufferViews[s.indices.bufferView]
        it = np.dtype(DTYPES[s.indices.componentType]).newbyteorder("<")
        idx = np.frombuffer(blob, dtype=it, count=s.count, offset=(iv.byteOffset or 0) + (s.indices.byteOffset or 0))
        if s.count and int(idx.max()) >= acc.count:
            raise InputError(f"accessors[{index}]: a sparse index is out of range")
        vv = gltf.bufferViews[s.values.bufferView]
        vals = np.frombuffer(blob, dtype=dtype, count=s.count * comps, offset=(vv.byteOffset or 0) + (s.values.byteOffset or 0))
        out[idx.astype(np.int64)] = vals.reshape(s.count, comps)
    return out


class Writer:
    """Appends accessors to the binary blob, each in a bufferView of its own (4-byte aligned)."""

    def __init__(self, gltf, blob):
        self.gltf, self.blob = gltf, bytearray(blob)

    def add(self, array, like=None, target=34962, type_=None, normalized=False):
        while len(self.blob) % 4:
            self.blob.append(0)
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<"), copy=False).tobytes()
        self.gltf.bufferViews.append(pygltflib.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target))
        self.blob += data
        comps = array.shape[1]
        ctype = {v: k for k, v in DTYPES.items()}[array.dtype.type]
        acc = pygltflib.Accessor(bufferView=len(self.gltf.bufferViews) - 1, componentType=ctype, count=array.shape[0],
                                 type=type_ or {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}[comps],
                                 normalized=(like.normalized if like is not None else normalized) or None)
        if like is not None and like.min is not None or type_ == "POSITION":
            acc.min = array.min(axis=0).tolist() if array.shape[0] else None
            acc.max = array.max(axis=0).tolist() if array.shape[0] else None
        if type_ == "POSITION":
            acc.type = "VEC3"
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1


def embed_image_files(gltf, path):
    """Images given by a file URI become data: URIs, so that the .glb written elsewhere keeps them."""
    import base64, os, urllib.parse
    for i, image in enumerate(gltf.images or []):
        if image.uri and not image.uri.startswith("data:"):
            name = urllib.parse.unquote(image.uri)
            if os.path.isabs(name) or ".." in name.replace("\\", "/").split("/"):
                raise InputError(f"images[{i}]: the URI {image.uri} lies outside the glTF's folder")
            with open(os.path.join(os.path.dirname(os.path.abspath(path)), name), "rb") as f:
                data = f.read()
            mime = image.mimeType or ("image/png" if data[:4] == b"\x89PNG" else "image/jpeg")
            image.uri = f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def attribute_items(attrs):
    return [(k, v) for k, v in attrs.__dict__.items() if v is not None]


def unwrap_primitive(gltf, blob, writer, prim, where, args):
    if prim.extensions and ("KHR_draco_mesh_compression" in prim.extensions):
        raise InputError(f"{where}: Draco-compressed; decompress it first")
    attrs = dict(attribute_items(prim.attributes))
    if "POSITION" not in attrs:
        raise InputError(f"{where}: no POSITION")
    if "TEXCOORD_1" in attrs and not args.replace:
        raise InputError(f"{where}: already has TEXCOORD_1 (--replace to unwrap it anew)")
    pos = read_accessor(gltf, blob, attrs["POSITION"])
    if pos.dtype != np.float32:
        raise InputError(f"{where}: POSITION is not float (quantized); dequantize it first")
    n = pos.shape[0]
    indices = read_accessor(gltf, blob, prim.indices).reshape(-1).astype(np.uint32) if prim.indices is not None else np.arange(n, dtype=np.uint32)
    if indices.size % 3 or (indices.size and indices.max() >= n):
        raise InputError(f"{where}: indices do not form triangles of its {n} vertices")
    atlas = xatlas.Atlas()
    atlas.add_mesh(np.ascontiguousarray(pos), indices.reshape(-1, 3))
    pack = xatlas.PackOptions()
    pack.resolution, pack.padding, pack.bilinear = args.resolution, args.padding, True
    atlas.generate(pack_options=pack)
    if atlas.atlas_count != 1:
        raise InputError(f"{where}: its charts need {atlas.atlas_count} atlases at {args.resolution} texels; raise --resolution")
    vmapping, new_indices, uvs = atlas[0]
    new_attrs = {}
    for name, index in attrs.items():
        if name == "TEXCOORD_1":
            continue
        data = read_accessor(gltf, blob, index)[vmapping]
        new_attrs[name] = writer.add(data, like=gltf.accessors[index], type_="POSITION" if name == "POSITION" else gltf.accessors[index].type)
    new_attrs["TEXCOORD_1"] = writer.add(uvs.astype(np.float32))
    if "TEXCOORD_0" not in new_attrs:
        new_attrs["TEXCOORD_0"] = new_attrs["TEXCOORD_1"]
    prim.attributes = pygltflib.Attributes(**new_attrs)
    if prim.targets:
        targets = []
        for t in prim.targets:
            targets.append({k: writer.add(read_accessor(gltf, blob, v)[vmapping], like=gltf.accessors[v]) for k, v in t.items()})
        prim.targets = targets
    prim.indices = writer.add(new_indices.reshape(-1, 1).astype(np.uint32), target=34963)
    return n, len(vmapping), atlas.chart_count


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--resolution", type=int, default=512, help="the atlas size in texels (the --lightmap size)")
    ap.add_argument("--padding", type=int, default=2, help="texels between charts (at least --lightmap-padding)")
    ap.add_argument("--replace", action="store_true", help="unwrap primitives that have a TEXCOORD_1 anew")
    args = ap.parse_args()
    if not args.output.lower().endswith(".glb"):
        print(f"add_lightmap_uvs: {args.output}: the output is a .glb", file=sys.stderr)
        return 2
    if not (16 <= args.resolution <= 8192) or not (0 <= args.padding <= 64):
        print("add_lightmap_uvs: --resolution must be 16..8192 and --padding 0..64", file=sys.stderr)
        return 2
    try:
        gltf = pygltflib.GLTF2().load(args.input)
        if gltf is None:
            raise InputError("cannot read it as glTF")
        if any(e in (gltf.extensionsRequired or []) for e in ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization")):
            raise InputError("compressed or quantized geometry (extensionsRequired); decompress it first")
        embed_image_files(gltf, args.input)
        if len(gltf.buffers) > 1:
            raise InputError(f"{len(gltf.buffers)} buffers: only files with one buffer are supported (merge them first, e.g. gltfpack)")
        gltf.convert_buffers(pygltflib.BufferFormat.BINARYBLOB)
        blob = gltf.binary_blob() or b""
        writer = Writer(gltf, blob)
        done = 0
        for m, mesh in enumerate(gltf.meshes):
            for p, prim in enumerate(mesh.primitives):
                if prim.mode not in (None, 4):
                    continue  # prtbake bakes TRIANGLES; strips and fans would need triangulating first
                v0, v1, charts = unwrap_primitive(gltf, blob, writer, prim, f"meshes[{m}].primitives[{p}]", args)
                print(f"meshes[{m}].primitives[{p}]: {v0} -> {v1} vertices, {charts} charts")
                done += 1
        if done == 0:
            raise InputError("no triangle primitive to unwrap")
        gltf.buffers = [pygltflib.Buffer(byteLength=len(writer.blob))]
        gltf.set_binary_blob(bytes(writer.blob))
        gltf.save_binary(args.output)
    except InputError as e:
        print(f"add_lightmap_uvs: {args.input}: {e}", file=sys.stderr)
        return 1
    except (OSError, ValueError, KeyError, IndexError, TypeError, struct.error) as e:
        print(f"add_lightmap_uvs: {args.input}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
