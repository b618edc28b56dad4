"""`passwmr falsify SPEC --claim NAME --budget N --seed S --out DIR`: search a spec's box for a
hypothesis-holding robot that breaks a claim of Theorem 1 (python/passwmr/falsify/)."""

from __future__ import annotations


def register(subparsers) -> None:
    from ..falsify.margins import CLAIMS
    from ..falsify.run import METHODS

    p = subparsers.add_parser(
        "falsify",
        help="search a spec's box for a counterexample to a claim of Theorem 1",
        description="Search the box that SPEC's distributions define (uniform/loguniform bounds; fixed "
        "columns stay fixed; the spec's supervisor, dt and t_end) for a robot whose hypotheses hold and "
        'whose run breaks CLAIM, by CMA-ES over the claim\'s margin (docs/semantics.md, "Margins"), each '
        "generation one batch through the core. Only hypothesis-holding robots (c_m > 0, c_m delta_o >= "
        'factor delta_m, decoupled) whose run is "ok" count. Writes DIR/counterexamples.parquet (one row '
        "per violating robot: every input column of simulate, so that passwmr.simulate of the row "
        "reproduces it), DIR/search.parquet (every robot evaluated) and DIR/shrunk.parquet. Exit status 0 "
        "when a counterexample was found, 1 when none within the budget, 2 on an error. Needs the "
        "package cmaes (pip install cmaes).",
    )
    p.add_argument("spec", metavar="SPEC", help="a sweep spec (TOML)")
    p.add_argument("--claim", default="phi_decreasing", choices=list(CLAIMS),
                   help="the claim to break (default phi_decreasing)")  # fmt: skip
    p.add_argument("--budget", type=int, default=1000, help="robot simulations of the search (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--out", metavar="DIR", default=None, help="directory for the parquet files")
    p.add_argument("--all", action="store_true", help="keep searching after the first counterexample")
    p.add_argument("--method", default="cma-es", choices=list(METHODS),
                   help="cma-es (default), lines, cross-entropy, or random: the spec's own distributions,"
                        " the baseline")  # fmt: skip
    p.add_argument("--supervisor", default=None, help="the arm to search, if the spec runs several")
    p.add_argument("--decouple", default=None, choices=["true", "false"], help="the arm's decoupling")
    p.add_argument("--no-shrink", action="store_true", help="do not look for a simpler counterexample")
    p.add_argument("--threads", type=int, default=None, help="threads of each batch (default: all cores)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..falsify import falsify

    result = falsify(
        args.spec, claim=args.claim, budget=args.budget, seed=args.seed, method=args.method, all=args.all,
        shrink_first=not args.no_shrink, supervisor=args.supervisor,
        decouple=None if args.decouple is None else args.decouple == "true", threads=args.threads,
        out=args.out,
    )  # fmt: skip
    print(result.report())
    if args.out:
        print(f"  written to {args.out}: counterexamples.parquet, search.parquet, shrunk.parquet")
    return 0 if result.found else 1
