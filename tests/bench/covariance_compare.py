#!/usr/bin/env python3
"""Compares two files of covariance blocks (eucsbademo --covariance format,
docs/formats.md): for each block present in both, the largest difference
of an entry over the largest diagonal entry of the block; prints the
worst over cameras and over points, and the median.

Usage: covariance_compare.py A B"""
import sys


def read(path):
    blocks = {}
    with open(path) as f:
        for line in f:
            t = line.split()
            if t:
                blocks[(t[0], int(t[1]))] = [float(v) for v in t[2:]]
    return blocks


def main():
    a, b = read(sys.argv[1]), read(sys.argv[2])
    errs = {"c": [], "p": []}
    for key, va in a.items():
        vb = b.get(key)
        if vb is None or len(vb) != len(va) or any(x != x for x in va + vb):
            continue  # absent, or NaN (a point not determined)
        k = int(round(len(va) ** 0.5))
        scale = max(abs(vb[r * k + r]) for r in range(k)) or 1.0
        errs[key[0]].append(max(abs(x - y) for x, y in zip(va, vb)) / scale)
    for kind, name in (("c", "cameras"), ("p", "points")):
        e = sorted(errs[kind])
        if e:
            print("%s: %d blocks compared, largest relative difference %.3g, "
                  "median %.3g" % (name, len(e), e[-1], e[len(e) // 2]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
