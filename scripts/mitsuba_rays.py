"""Traces lucent's recorded rays through Mitsuba 3's acceleration structure (Embree in the
LLVM variants), to time the searches alone.

    python mitsuba_rays.py VARIANT SCENE.xml RAYS.bin KIND COPIES REPEATS

RAYS.bin holds little-endian float32 records (origin xyz, direction xyz, tmax; tmax may be
infinite). KIND is "closest" (`ray_intersect_preliminary`) or "shadow" (`ray_test`). The rays
are traced COPIES times over in one wavefront, REPEATS times after one untimed pass (which
compiles the LLVM kernels); prints one JSON object: the Mitsuba version, the fastest timed
pass's wall seconds and the hits (or blocked rays) of one copy.
Run by `lucent bench-mitsuba --searches`.
"""
import json
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np


def main():
    variant, xml, rays_path, kind = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
    copies, repeats = int(sys.argv[5]), int(sys.argv[6])
    mi.set_variant(variant)
    scene = mi.load_file(xml)
    records = np.fromfile(rays_path, dtype="<f4").reshape(-1, 7)
    records = np.tile(records, (copies, 1))
    o, d, tmax = records[:, 0:3], records[:, 3:6], records[:, 6]
    # lucent's rays start on the surface they leave; Embree's segments start at t = 0, so
    # both ends move in by 1e-4 scene units (as Mitsuba's own spawned rays do) and a ray
    # does not find the surface it leaves, or the light it aims at.
    o = o + d * 1e-4
    tmax = np.where(np.isfinite(tmax), np.maximum(tmax - 2e-4, 0.0), 1e30).astype("f4")
    best, found = float("inf"), 0
    for k in range(repeats + 1):
        ray = mi.Ray3f(mi.Point3f(o[:, 0], o[:, 1], o[:, 2]),
                       mi.Vector3f(d[:, 0], d[:, 1], d[:, 2]), mi.Float(tmax), 0.0,
                       mi.Color0f())
        dr.eval(ray)
        dr.sync_thread()
        t0 = time.perf_counter()
        if kind == "closest":
            hit = scene.ray_intersect_preliminary(ray).is_valid()
        else:
            hit = scene.ray_test(ray)
        dr.eval(hit)
        # The LLVM backend runs kernels asynchronously: wait for this one before the clock.
        dr.sync_thread()
        if k > 0:
            best = min(best, time.perf_counter() - t0)
        found = int(np.asarray(hit)[: len(records) // copies].sum())
    print(json.dumps({"mitsuba": mi.__version__, "variant": variant, "seconds": best,
                      "hits": found, "rays": len(records)}))


if __name__ == "__main__":
    main()
