"""Path tracing against balance BDPT on the paper's test B at equal rays, from Python.

Renders scenes/test-b.json with path tracing and with balance BDPT at the same number of rays
(the sweeps' equal-ray budget: whole passes until the budget is reached), measures relMSE
against the committed reference (reference/test-b.exr) at a few budgets, and tries a weight
scheme written in Python: the power heuristic with beta = 1.5, checked against its Rust twin
`power:beta=1.5`. With matplotlib installed it draws the images and the noise-versus-work
curves into OUT/compare_schemes.png. About 20 s on 2 cores (--quick: a few seconds).
The numbers are one seed's: for confidence intervals over seeds, run a sweep (grdf.sweep).

    python crates/python/examples/compare_schemes.py [--out DIR] [--rays N] [--quick]
"""

import argparse
import time
from pathlib import Path

import numpy as np

import grdf

ROOT = Path(__file__).resolve().parents[3]
SCENE = ROOT / "scenes" / "test-b.json"
REFERENCE = ROOT / "reference" / "test-b.exr"


class PowerHeuristic:
    """Veach's power heuristic, w_i proportional to p_i^beta, written in Python."""

    strategies = "all"
    needs_pdfs = True

    def __init__(self, beta):
        self.beta = beta
        self.name = f"python-power:beta={beta}"

    def raw_weights(self, path):
        # rel_pdf[i] = p_i / p_s; the framework zeroes invalid strategies and renormalises.
        return [p**self.beta for p in path.rel_pdf]


def render(scheme, rays, threads):
    t = time.perf_counter()
    img, info = grdf.render(SCENE, rays=int(rays), scheme=scheme, seed=1, threads=threads,
                            sampler="independent", info=True)
    return img, info, time.perf_counter() - t


def tone_map(img, exposure=2.0):
    """sRGB of the image at +exposure stops (test-b is dark: +2 as in the README)."""
    x = np.clip(img * 2.0**exposure, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/python-example"))
    ap.add_argument("--rays", type=float, default=4e6,
                    help="equal-ray budget (default 4e6, the paper experiment's base)")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="a tenth of the budget (smoke test)")
    args = ap.parse_args()
    rays = args.rays / 10 if args.quick else args.rays
    reference = grdf.read_exr(REFERENCE)
    print(f"scene {SCENE.name}: {grdf.load_scene(SCENE)['width']}x"
          f"{grdf.load_scene(SCENE)['height']}, reference {REFERENCE.name}")

    # Path tracing and balance BDPT at equal rays, and noise versus work at 1/4, 1/2, 1 times.
    budgets = [rays / 4, rays / 2, rays]
    curves, spent, rows = {}, {}, {}
    for scheme in ["path-tracing", "balance"]:
        curves[scheme], spent[scheme] = [], []
        for b in budgets:
            img, info, secs = render(scheme, b, args.threads)
            rel = grdf.metrics.relmse(img, reference)
            curves[scheme].append(rel)
            spent[scheme].append(info["rays"]["total"])
            print(f"{scheme:>24}: {info['rays']['total']:.3e} rays, {info['spp']:3d} spp, "
                  f"{secs:5.1f} s, relMSE {rel:.4f}")
        rows[scheme] = (img, rel)
    ratio = rows["path-tracing"][1] / rows["balance"][1]
    print(f"relMSE path tracing / balance at {rays:.1e} rays: {ratio:.1f}")

    # A Python scheme (at a quarter of the budget: Python is slow), and its Rust twin to check
    # it against: equal to rounding.
    py_img, py_info, py_secs = render(PowerHeuristic(1.5), budgets[0], args.threads)
    rust_img, _, rust_secs = render("power:beta=1.5", budgets[0], args.threads)
    diff = np.abs(py_img - rust_img).max() / max(np.abs(rust_img).max(), 1e-9)
    py_rel = grdf.metrics.relmse(py_img, reference)
    rows[py_info["scheme"]] = (py_img, py_rel)
    print(f"{py_info['scheme']:>24}: {py_info['rays']['total']:.3e} rays, {py_info['spp']:3d} spp, "
          f"{py_secs:5.1f} s (its Rust twin power:beta=1.5: {rust_secs:.1f} s), relMSE {py_rel:.4f} "
          f"(balance at these rays: {curves['balance'][0]:.4f}); largest difference from the "
          f"twin {diff:.1e} of the peak")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return
    args.out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.4))
    panels = [("reference", reference, None)] + [(k, v[0], v[1]) for k, v in rows.items()]
    for ax, (title, img, rel) in zip(axes, panels):
        ax.imshow(tone_map(img))
        ax.set_title(title if rel is None else f"{title}\nrelMSE {rel:.4f}", fontsize=10)
        ax.axis("off")
    ax = axes[-1]
    for s, c in curves.items():
        ax.loglog(spent[s], c, "o-", label=s)
    ax.set_xlabel("rays traced")
    ax.set_ylabel("relMSE")
    ax.set_title("noise vs work (one seed)", fontsize=10)
    ax.legend()
    fig.suptitle(f"test B: path tracing and balance at {rays:.1e} rays (relMSE ratio {ratio:.1f}), "
                 f"{py_info['scheme']} at {py_info['rays']['total']:.1e} rays")
    fig.tight_layout()
    png = args.out / "compare_schemes.png"
    fig.savefig(png, dpi=80)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
