#!/usr/bin/env python3
"""Writes the seed inputs of fuzz_drivers (corpus/fuzz_drivers/seed-*):
small well-posed problems for each driver, in the byte layout that
fuzz_drivers.c decodes.  The fuzzer mutates them into ill-posed ones.
Usage: python3 make_driver_seeds.py [OUTDIR]"""
import os
import sys

MOTSTR, MOT, STR, MOTSTR_X, MOT_X, STR_X, EXT = range(7)


def num(v):
    """A moderate number: selector < 150, then (v * 16 + 128)."""
    b = int(round(v * 16)) + 128
    assert 0 <= b <= 255, v
    return bytes([0, b])


def seed(mode, n, m, cnp, pnp, mnp, ncon, mcon, itmax, flags, rate=0,
         ext=None, garbage=b""):
    out = bytearray([mode, n, m, cnp, pnp, mnp, ncon + 1, mcon + 1, itmax,
                     flags, rate])
    for k in range(4):                      # C: identity-like
        for l in range(4):
            out += num(1.0 if k == l else 0.25 * ((k + l) % 3 - 1))
    for k in range(4):                      # D
        for l in range(4):
            out += num(0.5 if k == l else 0.125 * ((k * l) % 3))
    for k in range(4):                      # q
        out += num(0.25 if k % 2 == 0 else -0.125)
    if flags & 16:
        out += bytes([1])
    out += bytes([0xff]) * ((n * m + 7) // 8)  # everything visible
    cnpe = 0 if mode in (STR, STR_X) else cnp
    pnpe = 0 if mode in (MOT, MOT_X) else pnp
    np_ = m * cnpe + n * pnpe
    for q in range(np_):
        out += num(((q * 7) % 11 - 5) / 8.0)
    nvis = n * m
    if flags & 128:
        out += bytes([128 + ((q * 5) % 9 - 4) for q in range(nvis * mnp)])
    else:
        for q in range(nvis * mnp):
            out += num(((q * 3) % 13 - 6) / 4.0)
    if flags & 1:
        for _ in range(nvis):
            if flags & 2:                    # L: identity
                for r in range(mnp):
                    for s in range(r + 1):
                        out += num(1.0 if r == s else 0.0)
            else:
                for r in range(mnp):
                    for s in range(mnp):
                        out += num(1.0 if r == s else 0.0)
    if flags & 4:                            # opts
        out += num(0.0625) + num(0) + num(0) + num(0) + num(0)
    if mode == EXT:
        out += bytes(ext)
    out += garbage
    return bytes(out)


SEEDS = {
    "motstr": seed(MOTSTR, 6, 3, 2, 2, 2, 0, 1, 5, 128),
    "motstr-cov": seed(MOTSTR, 5, 3, 3, 2, 2, 1, 1, 5, 128 | 1 | 2),
    "motstr-fd": seed(MOTSTR, 4, 4, 2, 3, 3, 0, 1, 3, 128 | 8),
    "mot": seed(MOT, 5, 3, 2, 0, 2, 0, 1, 5, 128),
    "str": seed(STR, 4, 3, 0, 3, 2, 1, 0, 5, 128),
    "motstr-x": seed(MOTSTR_X, 6, 3, 2, 2, 2, 0, 1, 5, 128),
    "mot-x-wrongjac": seed(MOT_X, 5, 3, 2, 0, 2, 0, 1, 4, 128 | 16),
    "str-x-cov": seed(STR_X, 4, 3, 0, 3, 2, 0, 0, 5, 128 | 1 | 2),
    "chkjac": seed(MOTSTR_X, 3, 3, 2, 2, 2, 0, 1, 0, 128),
    "garbage": seed(MOTSTR, 4, 3, 2, 2, 2, 0, 1, 5, 128, rate=40,
                    garbage=bytes([0, 205, 10, 206, 3, 213, 0, 208, 7,
                                   202, 1, 2, 3, 4, 5, 6, 7, 8])),
    # ext: e = damping | robust << 2 | 0x10 scale | 0x40 cam_fixed, then
    # stop_after | 4 callback | 8 * lists
    "ext-marquardt-huber": seed(EXT, 5, 3, 2, 2, 2, 0, 0, 5, 128,
                                ext=[1 | 1 << 2 | 0x10, 0, 160, 4]),
    "ext-cauchy-lists": seed(EXT, 5, 3, 2, 2, 2, 0, 0, 5, 128,
                             ext=[0 | 2 << 2 | 0x40, 0x01, 2 | 4 | 16]),
}

if __name__ == "__main__":
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_drivers")
    os.makedirs(outdir, exist_ok=True)
    for name, data in SEEDS.items():
        with open(os.path.join(outdir, "seed-" + name), "wb") as f:
            f.write(data)
    print("wrote %d seeds to %s" % (len(SEEDS), outdir))
