#!/usr/bin/env python3
"""Efficiency of grdf against Mitsuba 3 on one scene, measured side by side in one run.

Renders a grdf scene file (triangles, spheres, Lambert materials, area emitters) with
Mitsuba 3's `path` integrator (its best sampler for this, `multijitter`) in the variants asked
for, and with grdf's CLI for each scheme asked for, all at the same samples per pixel and image
size; measures the CPU seconds of each render and its MSE against a high-sample Mitsuba
reference, with the reference's own noise subtracted; prints

    renderer | Msamples/CPU-s | RMSE | efficiency vs the first grdf scheme

where efficiency = 1 / (MSE · CPU-s). Not part of CI (it needs Mitsuba and minutes of CPU).

Set-up:  pip install mitsuba==3.9.1 numpy
         apt-get install libllvm19   # for llvm_ad_rgb; DRJIT_LIBLLVM_PATH is set below
Run:     cargo build --release -p runner
         python3 benches/compare-mitsuba/compare.py            # Cornell box, 256 spp
         python3 benches/compare-mitsuba/compare.py --help

CPU seconds: for Mitsuba, the process CPU time of `mi.render` plus turning the result into an
array, after a warm-up render of the same size (so the LLVM variant's kernel compilation is
not charged to it); for grdf, the `cpu_seconds` of its sidecar (the render loop, all threads).
With `--repeat N` every render is timed N times, all renderers in turn, and the median used;
repeat i renders with seed `--seed` + i, so that the MSE, averaged over the repeats, is that of
N seeds (a single 256-spp image's MSE moves by 10 % and more with its seed: a few bright pixels
hold much of it). MSE: mean over pixels and channels of (x - ref)^2 minus the reference's own
noise (estimated from the difference of its two independent halves: E|a-b|^2/4 per value).
"""

import argparse
import glob
import hashlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def find_libllvm():
    """The newest libLLVM of version 15 or later (Dr.Jit needs opaque pointers)."""
    for v in range(25, 14, -1):
        for pat in (f"/usr/lib/x86_64-linux-gnu/libLLVM-{v}.so*", f"/usr/lib/x86_64-linux-gnu/libLLVM.so.{v}*",
                    f"/usr/lib/llvm-{v}/lib/libLLVM*.so*"):
            hits = sorted(glob.glob(pat))
            if hits:
                return hits[0]
    return None


def mitsuba_scene(path, tmp):
    """The grdf scene at `path` as a Mitsuba scene dictionary (raises on what it cannot map)."""
    import mitsuba as mi

    with open(path) as f:
        sc = json.load(f)
    cam = sc["camera"]
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": -1},
        "sensor": {
            "type": "perspective",
            "fov": cam["fov_deg"],
            "fov_axis": cam.get("fov_axis", "smaller"),
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["position"], target=cam["look_at"], up=cam["up"]
            ),
            "film": {
                "type": "hdrfilm",
                "width": cam["width"],
                "height": cam["height"],
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "multijitter", "sample_count": 1},
        },
    }
    mats = {}
    for name, m in sc["materials"].items():
        if m["type"] != "lambert":
            raise SystemExit(f"{path}: material `{name}`: only lambert maps to Mitsuba here")
        mats[name] = {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["albedo"]}}
    for k, s in enumerate(sc["shapes"]):
        bsdf = mats[s["material"]]
        extra = {}
        if "emission" in s:
            extra["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": s["emission"]}}
        if s["type"] == "triangles":
            # One OBJ per shape (flat: face normals), next to the scene's other temporaries.
            obj = os.path.join(tmp, f"shape{k}.obj")
            with open(obj, "w") as f:
                for t in s["triangles"]:
                    for v in t:
                        f.write("v %r %r %r\n" % tuple(v))
                for i in range(len(s["triangles"])):
                    f.write(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n")
            d[f"shape{k}"] = {"type": "obj", "filename": obj, "face_normals": True, "bsdf": bsdf, **extra}
        elif s["type"] == "sphere" and not s.get("inward", False):
            d[f"shape{k}"] = {
                "type": "sphere",
                "center": s["center"],
                "radius": s["radius"],
                "bsdf": bsdf,
                **extra,
            }
        else:
            raise SystemExit(f"{path}: shape {k}: type `{s['type']}` does not map to Mitsuba here")
    return d


def mitsuba_worker(args):
    """Runs in a subprocess: renders with one variant and writes image + timing."""
    import numpy as np

    import mitsuba as mi

    mi.set_variant(args.variant)
    with tempfile.TemporaryDirectory() as tmp:
        scene = mi.load_dict(mitsuba_scene(args.scene, tmp))
    if not args.no_warmup:
        # Warm-up at the same size: kernel compilation is not charged to the timed render.
        np.array(mi.render(scene, spp=args.spp, seed=args.seed + 7919))
    t0 = time.process_time()
    img = np.array(mi.render(scene, spp=args.spp, seed=args.seed))
    cpu = time.process_time() - t0
    np.save(args.npy, img.astype(np.float64))
    with open(args.npy + ".json", "w") as f:
        json.dump({"cpu_seconds": cpu}, f)


def run_mitsuba(variant, scene, spp, seed, tmp, warmup=True):
    npy = os.path.join(tmp, f"mitsuba-{variant}-{spp}-{seed}.npy")
    cmd = [sys.executable, __file__, "--worker", "--variant", variant, "--scene", scene,
           "--spp", str(spp), "--seed", str(seed), "--npy", npy]
    out = subprocess.run(cmd + ([] if warmup else ["--no-warmup"]), capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"Mitsuba {variant} failed:\n{out.stdout}\n{out.stderr}")
    import numpy as np

    with open(npy + ".json") as f:
        return np.load(npy), json.load(f)["cpu_seconds"]


def run_grdf(grdf, scene, scheme, spp, seed, sampler, rr_depth, tmp):
    import numpy as np

    import mitsuba as mi

    exr = os.path.join(tmp, f"grdf-{scheme.replace(':', '_')}-{spp}-rr{rr_depth}.exr")
    subprocess.run(
        [grdf, "render", scene, "--spp", str(spp), "--seed", str(seed), "--scheme", scheme,
         "--sampler", sampler, "--out", exr]
        # (an older binary for --also knows no --roulette-depth; 1 is its only roulette)
        + (["--roulette-depth", str(rr_depth)] if rr_depth != 1 else []),
        check=True, capture_output=True, text=True,
    )
    with open(exr[:-4] + ".json") as f:
        side = json.load(f)
    img = np.array(mi.Bitmap(exr), dtype=np.float64)[:, :, :3]
    return img, side["cpu_seconds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "cornell-box.json"))
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--ref-spp", type=int, default=4096, help="reference samples (two halves)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--grdf", default=os.path.join(ROOT, "target", "release", "grdf"))
    ap.add_argument("--also", action="append", default=[], metavar="LABEL=PATH",
                    help="another grdf binary (e.g. a build of an older commit) to render the first "
                         "scheme with, labelled LABEL; repeatable")
    ap.add_argument("--schemes", default="path-tracing,pt-mis,balance")
    ap.add_argument("--sampler", default="sobol")
    ap.add_argument("--repeat", type=int, default=1,
                    help="render everything this many times, round robin, repeat i with seed "
                         "--seed + i: the median CPU-s and the mean MSE over the repeats")
    ap.add_argument("--roulette-depths", default="1,5",
                    help="grdf's --roulette-depth values, each scheme rendered at each (1: the paper's "
                         "roulette from the first bounce; 5: Mitsuba's rr_depth default, which its rows use)")
    ap.add_argument("--variants", default="scalar_rgb,llvm_ad_rgb")
    ap.add_argument("--cache", default=os.path.join(ROOT, "target", "compare-mitsuba"),
                    help="folder for the cached reference")
    ap.add_argument("--json", help="also write the table as JSON here")
    # worker mode
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--variant", help=argparse.SUPPRESS)
    ap.add_argument("--npy", help=argparse.SUPPRESS)
    ap.add_argument("--no-warmup", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if "DRJIT_LIBLLVM_PATH" not in os.environ and find_libllvm():
        os.environ["DRJIT_LIBLLVM_PATH"] = find_libllvm()
    if args.worker:
        return mitsuba_worker(args)

    import numpy as np

    import mitsuba as mi

    mi.set_variant("scalar_rgb")  # for mi.Bitmap
    if not os.path.exists(args.grdf):
        raise SystemExit(f"{args.grdf}: not found; run `cargo build --release -p runner` first")
    with open(args.scene, "rb") as f:
        scene_hash = hashlib.sha256(f.read()).hexdigest()[:16]
    os.makedirs(args.cache, exist_ok=True)
    ref_variant = "llvm_ad_rgb" if "llvm_ad_rgb" in args.variants else args.variants.split(",")[0]
    ref_path = os.path.join(args.cache, f"ref-{scene_hash}-{args.ref_spp}-{ref_variant}.npz")
    with tempfile.TemporaryDirectory() as tmp:
        if not os.path.exists(ref_path):
            print(f"reference: {ref_variant}, 2 x {args.ref_spp // 2} spp ...", file=sys.stderr)
            a, _ = run_mitsuba(ref_variant, args.scene, args.ref_spp // 2, 1_000_003, tmp, False)
            b, _ = run_mitsuba(ref_variant, args.scene, args.ref_spp // 2, 2_000_003, tmp, False)
            np.savez(ref_path + ".tmp.npz", a=a, b=b)
            os.replace(ref_path + ".tmp.npz", ref_path)
        z = np.load(ref_path)
        a, b = z["a"][:, :, :3], z["b"][:, :, :3]
        ref = 0.5 * (a + b)
        ref_noise = float(np.mean((a - b) ** 2) / 4.0)
        pixels = ref.shape[0] * ref.shape[1]

        # Every renderer as (label, render): each render returns (image, CPU seconds).
        renderers = []
        depths = [int(k) for k in args.roulette_depths.split(",")]
        for scheme in args.schemes.split(","):
            for k in depths:
                renderers.append((f"grdf {scheme} ({args.sampler}, rr_depth {k})",
                                  lambda seed, scheme=scheme, k=k: run_grdf(
                                      args.grdf, args.scene, scheme, args.spp, seed,
                                      args.sampler, k, tmp)))
        for also in args.also:
            label, path = also.split("=", 1)
            scheme = args.schemes.split(",")[0]
            renderers.append((f"grdf {label} {scheme} ({args.sampler}, rr_depth {depths[0]})",
                              lambda seed, path=path, scheme=scheme: run_grdf(
                                  path, args.scene, scheme, args.spp, seed, args.sampler,
                                  depths[0], tmp)))
        for v in args.variants.split(","):
            renderers.append((f"Mitsuba 3 {v} path multijitter",
                              lambda seed, v=v: run_mitsuba(v, args.scene, args.spp, seed, tmp)))
        # Repeats go round all renderers in turn, so that a drift of the machine's speed
        # affects them alike; each repeat has a seed of its own, the same for every renderer.
        mses, cpus = ({label: [] for label, _ in renderers} for _ in range(2))
        for rep in range(args.repeat):
            for label, render in renderers:
                img, cpu = render(args.seed + rep)
                mses[label].append(float(np.mean((img[:, :, :3] - ref) ** 2)) - ref_noise)
                cpus[label].append(cpu)
        rows = [(label, statistics.mean(mses[label]), statistics.median(cpus[label]))
                for label, _ in renderers]

    table = []
    base = None
    for name, mse, cpu in rows:
        eff = 1.0 / (mse * cpu) if mse > 0 else math.inf
        base = base or eff
        table.append({
            "renderer": name, "spp": args.spp, "cpu_seconds": cpu,
            "msamples_per_cpu_second": pixels * args.spp / cpu / 1e6,
            "rmse": math.sqrt(max(mse, 0.0)), "mse": mse, "efficiency": eff,
            "efficiency_vs_first": eff / base,
            "cpu_seconds_runs": cpus[name], "mse_runs": mses[name],
            "seeds": [args.seed + r for r in range(args.repeat)],
        })
    print(f"scene {os.path.relpath(args.scene, ROOT)}, {ref.shape[1]}x{ref.shape[0]}, {args.spp} spp; "
          f"reference {ref_variant} {args.ref_spp} spp (own noise MSE {ref_noise:.2e}, subtracted); "
          f"CPU-s: median, MSE: mean of {args.repeat} interleaved run(s), seeds {args.seed}.."
          f"{args.seed + args.repeat - 1}")
    print(f"{'renderer':56} {'Msamples/CPU-s':>14} {'RMSE':>8} {'eff. vs first':>14}")
    for r in table:
        print(f"{r['renderer']:56} {r['msamples_per_cpu_second']:14.3f} {r['rmse']:8.5f} "
              f"{r['efficiency_vs_first']:14.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scene": args.scene, "scene_hash": scene_hash, "ref_spp": args.ref_spp,
                       "ref_noise_mse": ref_noise, "rows": table}, f, indent=1)


if __name__ == "__main__":
    main()
