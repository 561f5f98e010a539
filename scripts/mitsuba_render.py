"""Renders a scene exported by `lucent export mitsuba` with Mitsuba 3, once per seed.

    python mitsuba_render.py VARIANT SCENE.xml SPP OUT_PREFIX SEED [SEED ...]

Writes OUT_PREFIX-SEED.exr (float32 RGB) for each seed and prints one JSON object: the
Mitsuba version, the variant, and each render's wall time in seconds (scene loading, and the
LLVM variant's first JIT compilation, are timed apart from rendering). Run by `lucent harness`.
"""
import json
import sys
import time

import mitsuba as mi


def main():
    variant, xml, spp, prefix = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    seeds = [int(s) for s in sys.argv[5:]]
    mi.set_variant(variant)
    t0 = time.perf_counter()
    scene = mi.load_file(xml)
    load = time.perf_counter() - t0
    renders = []
    for seed in seeds:
        t0 = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=seed)
        # Force evaluation before stopping the clock (a no-op in scalar variants).
        pixels = mi.TensorXf(image).numpy()
        seconds = time.perf_counter() - t0
        path = f"{prefix}-{seed}.exr"
        mi.Bitmap(pixels, mi.Bitmap.PixelFormat.RGB).write(path)
        renders.append({"seed": seed, "seconds": seconds, "path": path})
    print(json.dumps({"mitsuba": mi.__version__, "variant": variant, "load_seconds": load,
                      "spp": spp, "renders": renders}))


if __name__ == "__main__":
    main()
