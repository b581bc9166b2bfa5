#!/usr/bin/env python3
"""Expected values for crates/runner/tests/flip_reference.rs from the reference implementations.

Usage (see the test's doc comment):
    GRDF_FLIP_EXPORT=/tmp/flipcases cargo test -p runner --test flip_reference -- --nocapture
    pip install flip-evaluator==1.7 scikit-image==0.25.2
    python3 scripts/flip-evaluator-check.py /tmp/flipcases

For each case it runs NVIDIA's flip-evaluator (HDR-FLIP on the EXRs, linear input; LDR-FLIP on
the PNGs, sRGB input; default 67 PPD, ACES, automatic exposures) and scikit-image's SSIM of the
images tone mapped as grdf displays them, and prints Rust `Expected` entries.
Optionally, with --compare FIGURE_DIR REFERENCE.exr, it prints flip-evaluator's
HDR-FLIP of every EXR in FIGURE_DIR against REFERENCE.exr (for docs/results.md).
"""
import os
import sys

import flip_evaluator as flip
import numpy as np

PROBES = [(0, 0), (17, 200), (128, 128), (201, 33), (255, 255)]
HDR = ["test-a-noise", "test-b-dark-noise", "cornell-shift", "cornell-half-black"]


def srgb_encode(v):
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1.0 / 2.4) - 0.055)


def ssim_interior(ref, test, exposure):
    from skimage.metrics import structural_similarity

    s = np.float32(2.0) ** np.float32(exposure)
    a = srgb_encode((test * s).astype(np.float32)).astype(np.float64)
    b = srgb_encode((ref * s).astype(np.float32)).astype(np.float64)
    return structural_similarity(
        a, b, channel_axis=2, gaussian_weights=True, sigma=1.5,
        use_sample_covariance=False, data_range=1.0)


def entry(name, fmap, mean, params, ssim):
    fmap = np.asarray(fmap, dtype=np.float32).reshape(fmap.shape[0], fmap.shape[1])
    f32 = lambda v: str(np.float32(v)) if np.isfinite(v) else "f32::NAN"
    probes = ", ".join(f32(fmap[y, x]) for (x, y) in PROBES)
    start = params.get("startExposure", float("nan"))
    stop = params.get("stopExposure", float("nan"))
    count = params.get("numExposures", 0)
    print("    Expected {")
    print('        name: "%s",' % name)
    print("        mean_f32: %r," % float(mean))
    print("        mean_f64: %r," % float(np.mean(fmap, dtype=np.float64)))
    print("        start: %s," % f32(start))
    print("        stop: %s," % f32(stop))
    print("        count: %d," % int(count))
    print("        probes: [%s]," % probes)
    print("        ssim_interior: %s," % (repr(float(ssim)) if np.isfinite(ssim) else "f64::NAN"))
    print("    },")


def main(d):
    print("const EXPECTED: &[Expected] = &[")
    for name in HDR:
        ref = np.asarray(flip.load(os.path.join(d, name + ".ref.exr")), dtype=np.float32)
        test = np.asarray(flip.load(os.path.join(d, name + ".test.exr")), dtype=np.float32)
        exposure = float(open(os.path.join(d, name + ".exposure")).read())
        fmap, mean, params = flip.evaluate(ref, test, "HDR", inputsRGB=False, applyMagma=False)
        entry(name, fmap, mean, params, ssim_interior(ref, test, exposure))
    ref = np.asarray(flip.load(os.path.join(d, "ldr-test-a.ref.png")), dtype=np.float32)
    test = np.asarray(flip.load(os.path.join(d, "ldr-test-a.test.png")), dtype=np.float32)
    fmap, mean, params = flip.evaluate(ref, test, "LDR", inputsRGB=True, applyMagma=False)
    entry("ldr-test-a", fmap, mean, {}, float("nan"))
    print("];")


def compare(figure_dir, reference):
    ref = np.asarray(flip.load(reference), dtype=np.float32)
    for f in sorted(os.listdir(figure_dir)):
        if f.endswith(".exr") and f != "reference.exr":
            test = np.asarray(flip.load(os.path.join(figure_dir, f)), dtype=np.float32)
            fmap, mean, params = flip.evaluate(ref, test, "HDR", inputsRGB=False, applyMagma=False)
            print("%s: flip-evaluator HDR-FLIP %.6f (map mean in f64 %.6f), exposures %.4f..%.4f (%d)" % (
                f, mean, float(np.mean(fmap, dtype=np.float64)), params["startExposure"],
                params["stopExposure"], params["numExposures"]))


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        main(sys.argv[1])
