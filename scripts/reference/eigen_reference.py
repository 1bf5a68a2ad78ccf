#!/usr/bin/python3
"""NumPy reference of the per-cell Eigen-Texture compression (host/eigen/cell_eigen.cpp).

Reads cell matrices exported by the C++ side (index.json + one .npy per cell, see
host/eigen/cell_export.h), compresses each with the same algorithm -- mean (scalar E of the
paper's Eq. 10, or per texel), eigen-decomposition of the smaller Gram matrix, k by the eigen
ratio of Eq. 13 with the same numerical-zero floor and max_k -- and prints one JSON object:
  {"cells": [{"id", "k", "ratio"}], "seconds", "cpu_seconds", "cells_per_s", "numpy"}
Timing covers the compression only (files are loaded first), as bench_eigen times the C++ side.
Run with Debian's /usr/bin/python3 (python3-numpy).
"""
import argparse
import json
import os
import sys
import time

import numpy as np


def choose_k(ev_desc, eigenratio, zero_eigen_rel, max_k):
    """Eq. 13 exactly as ChooseK in cell_eigen.cpp: sequential sums, largest first."""
    if ev_desc.size == 0 or not ev_desc[0] > 0.0:
        return 0
    usable = int(np.count_nonzero(ev_desc > zero_eigen_rel * ev_desc[0]))
    cap = min(usable, max_k) if max_k > 0 else usable
    csum = np.cumsum(ev_desc)  # sequential, so the total is summed in the same order as C++
    total = csum[-1]
    hits = np.nonzero(csum[:cap] >= eigenratio * total)[0]
    return int(hits[0]) + 1 if hits.size else cap


def compress_cell(X, eigenratio=0.999, mean="per-texel", zero_eigen_rel=1e-9, max_k=0):
    """Returns (mean, V (D x k), G (M x k), eigenvalues descending, k)."""
    M, D = X.shape
    Xa = X.astype(np.float64)
    if mean == "scalar":
        mu = np.float32(Xa.mean())
        Xa -= np.float64(mu)
    else:
        mu = Xa.mean(axis=0).astype(np.float32)
        Xa -= mu.astype(np.float64)
    if M <= D:
        w, U = np.linalg.eigh(Xa @ Xa.T)
    else:
        w, U = np.linalg.eigh(Xa.T @ Xa)
    r = min(M, D)
    w = np.maximum(w[::-1][:r], 0.0)
    U = U[:, ::-1]
    k = choose_k(w, eigenratio, zero_eigen_rel, max_k)
    if M <= D:
        V = Xa.T @ U[:, :k]
        V /= np.linalg.norm(V, axis=0)
    else:
        V = U[:, :k].copy()
    V = V.astype(np.float32)
    G = (Xa @ V.astype(np.float64)).astype(np.float32)
    return mu, V, G, w, k


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", help="folder with index.json and the cell .npy files")
    ap.add_argument("--eigenratio", type=float, default=0.999)
    ap.add_argument("--mean", choices=["scalar", "per-texel"], default="per-texel")
    ap.add_argument("--zero-eigen-rel", type=float, default=1e-9)
    ap.add_argument("--max-k", type=int, default=0)
    ap.add_argument("--out", help="write the JSON here instead of stdout")
    a = ap.parse_args()

    with open(os.path.join(a.dir, "index.json")) as f:
        index = json.load(f)
    if index.get("format") != "etex-cells-1":
        sys.exit(f"{a.dir}/index.json: not an etex-cells-1 index")
    cells = [(c["id"], np.load(os.path.join(a.dir, c["file"]))) for c in index["cells"]]

    results = []
    t0 = time.perf_counter()
    c0 = time.process_time()
    for cid, X in cells:
        _, _, _, w, k = compress_cell(X, a.eigenratio, a.mean, a.zero_eigen_rel, a.max_k)
        total = np.cumsum(w)[-1] if w.size else 0.0
        results.append({"id": cid, "k": k, "ratio": float(np.sum(w[:k]) / total) if total > 0 else 1.0})
    seconds = time.perf_counter() - t0
    cpu_seconds = time.process_time() - c0

    out = {"cells": results, "seconds": seconds, "cpu_seconds": cpu_seconds,
           "cells_per_s": len(cells) / seconds if seconds > 0 else 0.0,
           "numpy": np.__version__}
    text = json.dumps(out)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    else:
        print(text)


if __name__ == "__main__":
    main()
