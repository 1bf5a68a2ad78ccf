#!/usr/bin/python3
"""What sharing one eigenspace across neighbouring triangles would save (offline study, docs/cells.md).

Reads cell matrices written by `etex compress ... --export-cells DIR` (host/eigen/cell_export.h) and
the mesh they were cut from, groups edge-adjacent triangles into patches of up to P triangles
(breadth-first from random seeds, normals within acos(--normal-dot) of the seed's), and compresses
each patch's concatenated rows at the same eigen ratio as etex (per-texel mean, Eq. 13). A patch's
rows are the poses every one of its triangles has a row for (rows outside that are counted as lost,
not imputed). Prints one JSON line per P: cells, mean k, values stored (G = k M, V = k D, mean = D),
the rows' values and the RMS residual per value left outside the kept dimensions.
P = 1 is the layout etex uses (one cell per triangle). Run with Debian's /usr/bin/python3.
"""
import argparse
import collections
import json
import os

import numpy as np


def read_ply_faces(path):
    """Vertex positions and faces of a binary little-endian PLY with float vertex properties."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                raise SystemExit(f"{path}: no end_header")
            header.append(line.decode("ascii", "replace").strip())
            if header[-1] == "end_header":
                break
        if "format binary_little_endian 1.0" not in header:
            raise SystemExit(f"{path}: only binary little-endian PLY is read here")
        sizes = {"float": "<f4", "uchar": "u1", "int": "<i4", "uint": "<u4", "double": "<f8"}
        props, nv, nf, elem = [], 0, 0, None
        for h in header:
            w = h.split()
            if w[:1] == ["element"]:
                elem = w[1]
                if elem == "vertex":
                    nv = int(w[2])
                elif elem == "face":
                    nf = int(w[2])
            elif w[:1] == ["property"] and elem == "vertex":
                props.append((w[2], sizes[w[1]]))
        vdt = np.dtype(props)
        verts = np.frombuffer(f.read(nv * vdt.itemsize), vdt)
        fdt = np.dtype([("n", "u1"), ("i", "<i4", 3)])
        faces = np.frombuffer(f.read(nf * fdt.itemsize), fdt)
        if np.any(faces["n"] != 3):
            raise SystemExit(f"{path}: faces must be triangles")
    P = np.stack([verts["x"], verts["y"], verts["z"]], axis=1).astype(np.float64)
    return P, faces["i"]


def k_and_residual(X, ratio):
    Xa = X - X.mean(axis=0)
    M, D = Xa.shape
    w = np.linalg.eigvalsh(Xa @ Xa.T if M <= D else Xa.T @ Xa)[::-1]
    w = np.maximum(w, 0.0)
    total = w.sum()
    if total <= 0:
        return 0, 0.0
    k = int(np.nonzero(np.cumsum(w) >= ratio * total)[0][0]) + 1
    return k, float(w[k:].sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", help="the mesh the cells were cut from (PLY)")
    ap.add_argument("cells", help="folder written by etex compress --export-cells")
    ap.add_argument("--patch", default="1,4,16", help="patch sizes P to try, comma-separated")
    ap.add_argument("--eigenratio", type=float, default=0.999)
    ap.add_argument("--normal-dot", type=float, default=0.8)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    V, F = read_ply_faces(a.mesh)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None] + 1e-30
    by_edge = collections.defaultdict(list)
    for t, (x, y, z) in enumerate(F):
        for u, v in ((x, y), (y, z), (z, x)):
            by_edge[(min(u, v), max(u, v))].append(t)
    adj = [[] for _ in range(len(F))]
    for ts in by_edge.values():
        for s in ts:
            adj[s].extend(t for t in ts if t != s)

    with open(os.path.join(a.cells, "index.json")) as f:
        index = json.load(f)
    if index.get("format") != "etex-cells-1":
        raise SystemExit(f"{a.cells}/index.json: not an etex-cells-1 index")
    cells = {c["id"]: (np.load(os.path.join(a.cells, c["file"])).astype(np.float64), np.asarray(c["poses"]))
             for c in index["cells"]}
    if max(cells) >= len(F):
        raise SystemExit(f"{a.cells}: cell ids beyond the mesh's {len(F)} faces: another mesh?")

    for P in [int(p) for p in a.patch.split(",")]:
        taken = np.zeros(len(F), bool)
        out = collections.Counter()
        ks = []
        for seed in np.random.default_rng(a.seed).permutation(len(F)):
            if taken[seed] or seed not in cells:
                continue
            patch, queue = [seed], collections.deque([seed])
            taken[seed] = True
            while queue and len(patch) < P:
                for t in adj[queue.popleft()]:
                    if len(patch) < P and not taken[t] and t in cells and n[t] @ n[seed] > a.normal_dot:
                        taken[t] = True
                        patch.append(t)
                        queue.append(t)
            common = set(cells[patch[0]][1])
            for t in patch[1:]:
                common &= set(cells[t][1])
            common = np.array(sorted(common))
            groups = [patch] if len(common) >= 2 or len(patch) == 1 else [[t] for t in patch]
            for g in groups:
                poses = common if len(g) > 1 else cells[g[0]][1]
                X = np.hstack([cells[t][0][np.searchsorted(cells[t][1], poses)] for t in g])
                M, D = X.shape
                k, resid = k_and_residual(X, a.eigenratio)
                ks.append(k)
                out["G"] += k * M
                out["V"] += k * D
                out["mean"] += D
                out["values"] += M * D
                out["resid"] += resid
                out["rows_lost"] += sum(len(cells[t][1]) for t in g) - M * len(g)
                out["rows"] += sum(len(cells[t][1]) for t in g)
        stored = out["G"] + out["V"] + out["mean"]
        print(json.dumps({"P": P, "cells": len(ks), "avg_k": round(float(np.mean(ks)), 3),
                          "stored_G": out["G"], "stored_V": out["V"], "stored_mean": out["mean"],
                          "stored": stored, "row_values": out["values"],
                          "rms_residual": round(float(np.sqrt(out["resid"] / out["values"])), 4),
                          "rows_lost_fraction": round(out["rows_lost"] / out["rows"], 4)}), flush=True)


if __name__ == "__main__":
    main()
