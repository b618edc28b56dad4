"""`passwmr check-claims sweeps/<study> DIR`: recompute every number a study's README states.

The claims are sweeps/<study>/claims.toml (passwmr.claims, docs/claims.md); DIR is the dataset
that `passwmr sweep sweeps/<study>.toml --out DIR` wrote. Prints stated against measured for each
claim; exit 0 when all agree, 1 when any claim does not (or its number is not in the README),
2 on an error (a bad claims file, an incomplete dataset, a dataset of another spec)."""

from __future__ import annotations

from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "check-claims",
        help="recompute the numbers a study's README states (claims.toml) from its dataset",
        description="Recompute each claim of STUDY/claims.toml on the dataset DIR and print stated against "
        "measured. Exit 1 if a claim does not agree with the data (or its stated number is no longer in "
        "STUDY/README.md), 2 on an error. DIR must hold the complete sweep of the spec STUDY.toml beside the "
        "folder (with --reduced: that spec with the claims file's [reduced] samples or replicates).",
    )
    p.add_argument("study", metavar="STUDY", help="the study folder, e.g. sweeps/decoupling")
    p.add_argument("dir", metavar="DIR", help="the dataset written by passwmr sweep STUDY.toml")
    p.add_argument(
        "--reduced", action="store_true",
        help="check only the claims marked reduced, on a run of the spec with [reduced] samples",
    )  # fmt: skip
    p.set_defaults(run=run)


def run(args) -> int:
    from ..claims import check, read_claims, table
    from ..sweep import load

    study = Path(args.study)
    data = load(args.dir)
    _same_spec(study, data, read_claims(study).reduced if args.reduced else None)
    outcomes = check(study, data, reduced=args.reduced)
    print(table(outcomes))
    bad = [o for o in outcomes if not (o.ok and o.in_readme)]
    print(f"{study.name}: {len(outcomes) - len(bad)} of {len(outcomes)} claims agree with {args.dir}")
    for o in bad:
        why = "the data disagree" if not o.ok else "the stated number is not in README.md"
        print(f"claim {o.claim.name!r}: stated {o.claim.stated.text}, measured {o.measured}: {why}")
    return 1 if bad else 0


def reduced_spec(study: Path, reduced: dict | None):
    """The spec STUDY.toml, with the sweep keys of [reduced] (samples, replicates) if given."""
    from ..sweep import from_dict
    from ..sweep import spec as spec_module

    path = study.with_suffix(".toml")
    text, name = spec_module.read_file(path)
    data = spec_module.tomllib.loads(text)
    data.setdefault("sweep", {}).update(reduced or {})
    return from_dict(data, name=name)


def _same_spec(study: Path, data, reduced: dict | None) -> None:
    """Refuse an incomplete dataset, or one of another spec than STUDY.toml (with [reduced], if given)."""
    from ..errors import InvalidInputError
    from ..sweep import spec as spec_module

    path = study.with_suffix(".toml")
    given = reduced_spec(study, reduced)
    differences = spec_module.differences(data.spec.canonical(), given.canonical())
    if differences:
        raise InvalidInputError(f"{data.root}: not the sweep of {path}: {differences[0]}")
    if not data.complete:
        done = len(data.teams if hasattr(data, "teams") else data.robots)
        total = data.spec.n_teams if hasattr(data, "teams") else data.spec.n_robots
        raise InvalidInputError(f"{data.root}: incomplete ({done} of {total}); finish the sweep first")
