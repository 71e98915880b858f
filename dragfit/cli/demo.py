"""``dragfit demo``: the whole pipeline on the bundled data, with a report (docs/cli.md)."""

from __future__ import annotations

from dragfit.cli._common import emit_json, progress


def register(sub) -> None:
    p = sub.add_parser("demo",
                       description="The whole pipeline on the bundled OpenFOAM cases of cfd_data/: writes "
                                   "report.md and report.html (figures embedded) with the paper's Figs. 5-12 and "
                                   "14 regenerated and captioned, the coefficient table (JSON, CSV, NetCDF), the "
                                   "validation and a summary of the paper's findings. No network and no OpenFOAM "
                                   "needed.")
    p.add_argument("--out", default="dragfit-demo", metavar="DIR", help="report folder (default: dragfit-demo)")
    p.add_argument("--cfd-data", metavar="DIR", help="a folder of raw CFD case folders, ingested, in the layout of a "
                                                     "source checkout's cfd_data/ (default: the CFD data bundled "
                                                     "with the package, the same cases ingested)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object instead of text")
    p.set_defaults(func=run, parameters={"out_dir": "--out", "cfd_dir": "--cfd-data"})


def run(args) -> int:
    from dragfit.demo import run_demo, summary_lines

    summary = run_demo(args.out, args.cfd_data, progress=progress)
    if args.json:
        emit_json(summary)
    else:
        print("\n".join(summary_lines(summary)))
    return 0
