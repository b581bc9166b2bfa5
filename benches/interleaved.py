#!/usr/bin/env python3
"""Speed of two or more grdf builds, measured by interleaved renders.

On a shared machine one render's timing moves by 5-15 % with what else runs on the host, far
more than most changes to the renderer, so one timed run of each build says little. This
renders the same scene with every build in turn, round after round (each round in the other
order than the last, so that a drift of the machine within a round favours no build), and
prints for each build its best and median samples per CPU-second and the median over rounds
of its ratio to the first build's render of the same round: a ratio of renders made seconds
apart, which the drift moves much less. Not part of CI.

    cargo build --release -p runner && cp target/release/grdf /tmp/grdf-before
    ... change, build ...
    python3 benches/interleaved.py before=/tmp/grdf-before after=target/release/grdf \\
        --scene scenes/cornell-box.json --scheme path-tracing --spp 16 --rounds 10 \\
        --same-bits -- --roulette-depth 3

Arguments after `--` go to every `grdf render`. Renders use one thread (`--threads`) unless
told otherwise, since CPU seconds per sample are what the builds are compared on. With
`--same-bits`, every build's image of the first round is compared byte by byte with the
first build's (the same seed and arguments): a change meant to leave images alone must show
"same". Every render writes into a temporary folder of this run's, removed at the end.
"""

import argparse
import filecmp
import json
import os
import statistics
import subprocess
import sys
import tempfile


def render(binary, args, out):
    cmd = [binary, "render", *args, "--out", out]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr.strip()}")
    with open(out[: -len(".exr")] + ".json") as f:
        return json.load(f)["samples_per_cpu_second"]


def builds(specs):
    out = []
    for spec in specs:
        label, sep, path = spec.partition("=")
        if not sep or not label or not path:
            raise SystemExit(f"a build is LABEL=PATH, not `{spec}`")
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            raise SystemExit(f"build `{label}`: `{path}` is not an executable file")
        if label in (b[0] for b in out):
            raise SystemExit(f"build label `{label}` given twice")
        out.append((label, path))
    if len(out) < 2:
        raise SystemExit("give at least two builds (LABEL=PATH) to compare")
    return out


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1 :]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("builds", nargs="+", metavar="LABEL=PATH", help="grdf binaries; ratios are to the first")
    ap.add_argument("--scene", default="scenes/cornell-box.json")
    ap.add_argument("--scheme", default="path-tracing")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--same-bits", action="store_true", help="compare the first round's images byte by byte")
    ap.add_argument("--json", help="also write the measurements here (JSON)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.spp < 1 or args.threads < 0:
        raise SystemExit("--rounds and --spp must be at least 1, --threads at least 0")
    if not os.path.isfile(args.scene):
        raise SystemExit(f"scene file `{args.scene}` not found")
    bs = builds(args.builds)
    if args.json and os.path.exists(args.json):
        inputs = [args.scene, *(path for _, path in bs)]
        if any(os.path.samefile(args.json, p) for p in inputs):
            raise SystemExit(f"--json `{args.json}` is an input of this run: give another path")
    common = [args.scene, "--scheme", args.scheme, "--spp", str(args.spp), "--threads", str(args.threads), *extra]

    rates = {label: [] for label, _ in bs}
    with tempfile.TemporaryDirectory(prefix="grdf-interleaved-") as tmp:
        for r in range(args.rounds):
            order = range(len(bs)) if r % 2 == 0 else reversed(range(len(bs)))
            for i in order:
                label, path = bs[i]
                out = os.path.join(tmp, f"{i}-{r}.exr")
                rates[label].append(render(path, common, out))
            print(f"round {r + 1}/{args.rounds}: " + "  ".join(f"{l} {rates[l][-1] / 1e6:.3f}" for l, _ in bs),
                  file=sys.stderr, flush=True)
        same = None
        if args.same_bits:
            first = os.path.join(tmp, "0-0.exr")
            same = {label: filecmp.cmp(first, os.path.join(tmp, f"{i}-0.exr"), shallow=False)
                    for i, (label, _) in enumerate(bs)}

    base = rates[bs[0][0]]
    print(f"{args.scene}, {args.scheme}, {args.spp} spp, {args.threads} thread(s), {args.rounds} rounds"
          + (f", extra: {' '.join(extra)}" if extra else ""))
    print(f"{'build':<16} {'best Ms/CPU-s':>14} {'median':>8} {'median ratio':>13} {'ratio range':>15}"
          + ("  image" if same is not None else ""))
    rows = []
    for label, path in bs:
        xs = rates[label]
        ratios = [x / b for x, b in zip(xs, base)]
        row = {"label": label, "path": path, "samples_per_cpu_second": xs, "best": max(xs),
               "median": statistics.median(xs), "median_ratio": statistics.median(ratios),
               "ratio_min": min(ratios), "ratio_max": max(ratios)}
        if same is not None:
            row["same_bits_as_first"] = same[label]
        rows.append(row)
        print(f"{label:<16} {max(xs) / 1e6:>14.3f} {row['median'] / 1e6:>8.3f} {row['median_ratio']:>13.3f} "
              f"{min(ratios):>7.3f}-{max(ratios):<7.3f}" + (f"  {'same' if same[label] else 'DIFFERENT'}"
                                                             if same is not None else ""))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scene": args.scene, "scheme": args.scheme, "spp": args.spp, "threads": args.threads,
                       "rounds": args.rounds, "extra": extra, "builds": rows}, f, indent=1)
    if same is not None and not all(same.values()):
        sys.exit(1)


if __name__ == "__main__":
    main()
