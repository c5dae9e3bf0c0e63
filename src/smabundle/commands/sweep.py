"""``smabundle sweep --experiment E --controller C --samples N [--vary NAME=LO:HI ...] --out DIR``."""

from __future__ import annotations

import json

from .. import cli


def run(args) -> int:
    from ..sweep.output import _json_safe, write_outputs
    from ..sweep.runner import run_sweep

    config = cli.config_from_args(args)
    result = run_sweep(config, args.experiment, args.controller, args.samples, args.vary, seed=args.seed,
                       workers=args.workers, scheduler=args.scheduler, noise=not args.no_noise,
                       progress=not args.quiet, worst=args.worst)
    files = write_outputs(args.out, result, figure=not args.no_figure)
    s = result.summary
    if args.json:
        print(json.dumps(_json_safe({**s, "files": files}), indent=2))
        return 0
    print(f"{s['controller']} on {s['experiment']}: {s['samples']} samples in {result.elapsed_s:.1f} s "
          f"(seed {s['seed']}; varied: {', '.join(f'{k}={a:g}:{b:g}' for k, (a, b) in s['vary'].items()) or 'nothing'})")
    print(f"  {'metric':<26} {'min':>10} {'p5':>10} {'p50':>10} {'p95':>10} {'max':>10}")
    for key, d in s["metrics"].items():
        cells = " ".join(f"{'n/a' if d[q] is None else format(d[q], '.4g'):>10}" for q in ("min", "p5", "p50", "p95", "max"))
        print(f"  {key:<26} {cells}" + (f"  ({d['undefined']} undefined)" if d["undefined"] else ""))
    print("  fraction meeting the paper's figures:")
    for t in s["targets"]:
        print(f"    {100 * t['fraction_meeting']:5.1f} %  {t['figure']} {t['quantity']} ({t['published']}, {t['tolerance']})")
    print(f"    {100 * s['fraction_meeting_all']:5.1f} %  all of them")
    w = s["worst"]
    print(f"  worst samples by {w['ranked_by']}:")
    for row in w["samples"]:
        params = ", ".join(f"{k}={v:.4g}" for k, v in row["parameters"].items())
        val = row.get(w["ranked_by"])
        print(f"    #{row['sample']}: {w['ranked_by']}={'n/a' if val is None else format(val, '.4g')}"
              f" ({params}); fails {len(row['failed_targets'])}")
    for kind, path in files.items():
        print(f"  wrote {kind}: {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep", help="Monte Carlo robustness sweep over the plant's parameters",
        description="Run one experiment for N samples of the plant's parameters (Latin hypercube over "
                    "the --vary ranges; the controller is designed on the nominal configuration) and "
                    "report the distribution of every metric, the fraction meeting the paper's figures "
                    "and the worst samples.",
    )
    p.add_argument("--experiment", choices=("step", "staircase", "square"), default="square")
    p.add_argument("--controller", choices=("lqr", "h2", "pid"), default="lqr")
    p.add_argument("--samples", type=int, default=100, metavar="N")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=LO:HI",
                   help="h, R, ambient, mass, wire_spread (multiplier of the spread section) or "
                        "section.field; repeatable")
    p.add_argument("--seed", type=int, default=0, help="seed of the draw and of the shared sensor noise")
    p.add_argument("--workers", type=int, default=None, metavar="K",
                   help="local processes (default: every CPU; 1 = this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on an existing Dask cluster")
    p.add_argument("--no-noise", action="store_true", help="ideal sensors")
    p.add_argument("--worst", type=int, default=5, metavar="K", help="worst samples to list")
    p.add_argument("--no-figure", action="store_true", help="skip histograms.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, metavar="DIR", help="write samples.csv, summary.json, histograms.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    cli.add_config_arguments(p)
    p.set_defaults(func=run)
