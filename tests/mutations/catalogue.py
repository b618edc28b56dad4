"""The catalogue of paper-level mutations: bugs a careful reader could make in BOTH twins.

Each mutation is a text patch of the Rust core and the equivalent patch of the numpy reference
(python/passwmr/reference.py): the same misreading of the paper in both, which the cross-check
(core against reference) cannot see. For each one this script checks, in a temporary copy of the
repository, that

- `cargo test -p passwmr-core --release` alone fails with the core patched, and
- `pytest -m "not crosscheck"` (the suite without the twin comparisons) fails with the reference
  patched (and, with --rebuild, with the core patched too: the native module is rebuilt from the
  patched core, so both twins carry the bug).

Only a test failure counts as caught (cargo: a failing test, not a compile error; pytest: exit
status 1). The tests and files most likely to fail run first (the core's test modules by name, in
its one test binary) and a stage stops at its first failure, so a caught mutation is cheap; an
uncaught one runs everything.

    python tests/mutations/catalogue.py                 # every mutation, both stages
    python tests/mutations/catalogue.py --only rk4_weight --stage cargo
    python tests/mutations/catalogue.py --list

The table goes to stdout (and to --out if given). Not run in CI (minutes per mutation); the tests
it relies on are. See docs/testing.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CORE = "rust/core/src/"
REF = "python/passwmr/reference.py"


@dataclasses.dataclass(frozen=True)
class Mutation:
    name: str
    what: str
    core: tuple[tuple[str, str, str], ...]  # (file, old, new), old occurring exactly once
    reference: tuple[tuple[str, str, str], ...]


MUTATIONS = (
    Mutation(
        "kappa_v_as_v2", "kappa_v = v^2 instead of m v^2/2 (condition 1)",
        ((CORE + "model.rs", "self.m * v * v * 0.5", "v * v"),),
        ((REF, 'kappa_v = p["m"] * v**2 / 2', "kappa_v = v**2"),
         (REF, "seen_kappa_v = m_hat * seen[3] ** 2 / 2", "seen_kappa_v = seen[3] ** 2")),
    ),
    Mutation(
        "c1_threshold_doubled", "condition 1)'s threshold 4 b^2 c_m^2 delta_o^2/m",
        ((CORE + "bounds.rs", "2.0 * b * b * c_m * c_m", "4.0 * b * b * c_m * c_m"),),
        ((REF, 'return 2 * p["b"] ** 2', 'return 4 * p["b"] ** 2'),),
    ),
    Mutation(
        "bound15_sin_psi_o", "(15) with sin(psi_o) for sin(psi_o - dpsi)",
        ((CORE + "bounds.rs", "(psi_o(theta1, theta2) - dpsi).sin()", "psi_o(theta1, theta2).sin()"),),
        ((REF, "np.sin(psi_o - dpsi)", "np.sin(psi_o)"),),
    ),
    Mutation(
        "phi_decreasing_not_latest", "phi_decreasing never compares with the latest phi",
        ((CORE + "run.rs", "b.phi_last_outside = phi.0[i];", ""),),
        ((REF, "last_phi_out[j] = np.where(out, phi[j], last_phi_out[j])", "pass"),),
    ),
    Mutation(
        "sign_6_decoupling_u_v", "(6): +m d w^2 for -m d w^2 in u_v",
        ((CORE + "control.rs", "self.estimate.coriolis(s[V], s[W]) - feedback",
          "({ let c = self.estimate.coriolis(s[V], s[W]); Vector2::new(-c[0], c[1]) }) - feedback"),),
        ((REF, "u_v = -m_hat * d_hat * w * w * on", "u_v = m_hat * d_hat * w * w * on"),),
    ),
    Mutation(
        "sign_6_decoupling_u_w", "(6): -m d w v for +m d w v in u_w",
        ((CORE + "control.rs", "self.estimate.coriolis(s[V], s[W]) - feedback",
          "({ let c = self.estimate.coriolis(s[V], s[W]); Vector2::new(c[0], -c[1]) }) - feedback"),),
        ((REF, "u_w = m_hat * d_hat * w * v * on", "u_w = -m_hat * d_hat * w * v * on"),),
    ),
    Mutation(
        "coriolis_dropped", "(2): the Coriolis term m d w^2 of the v equation dropped",
        ((CORE + "model.rs", "(u[0] - q_nu[0]) * (T::splat(1.0)", "u[0] * (T::splat(1.0)"),),
        ((REF, '(u_v + p["m"] * p["d"] * w * w) / p["m"]', 'u_v / p["m"]'),),
    ),
    Mutation(
        "dwell_off_by_one", "the dwell k - k_last > n_d for >= n_d",
        ((CORE + "supervisor.rs", "steps_since >= self.n_d", "steps_since > self.n_d"),),
        ((REF, 'dwell = k - k_last >= p["n_d"]', 'dwell = k - k_last > p["n_d"]'),),
    ),
    Mutation(
        "ratio13_phi", "the ratio of (13) over phi_v instead of sqrt(phi_v)",
        ((CORE + "run.rs", "let ratio = dist_new / phi.0[i].sqrt();", "let ratio = dist_new / phi.0[i];"),),
        ((REF, "ratio = dist_new / np.sqrt(phi[j])", "ratio = dist_new / phi[j]"),),
    ),
    Mutation(
        "level_set_delta_o", "the level set L = {phi_v <= delta_o} (not delta_o^2)",
        ((CORE + "params.rs", "level: self.delta_o * self.delta_o,", "level: self.delta_o,"),),
        ((REF, 'delta_o2 = p["delta_o"] ** 2', 'delta_o2 = p["delta_o"]'),
         (REF, 'c3 = (phi > p["delta_o"] ** 2)', 'c3 = (phi > p["delta_o"])')),
    ),
    Mutation(
        "c3_inequality_reversed", "condition 3a) as inside L (phi_v <= delta_o^2)",
        ((CORE + "supervisor.rs", "(phi_v > self.level) | (sigma", "(phi_v <= self.level) | (sigma"),),
        ((REF, 'c3 = (phi > p["delta_o"] ** 2)', 'c3 = (phi <= p["delta_o"] ** 2)'),),
    ),
    Mutation(
        "rk4_weight", "RK4 weights (2, 2, 1, 1) for (1, 2, 2, 1) in the run's step",
        ((CORE + "integrator.rs",
          "let step = s + (k1 + (k2 + k3) * T::splat(2.0) + k4) * sixth;",
          "let step = s + ((k1 + k2) * T::splat(2.0) + k3 + k4) * sixth;"),),
        ((REF, "s + dt / 6 * (a + 2 * b + 2 * c + d)", "s + dt / 6 * (2 * a + 2 * b + c + d)"),),
    ),
)  # fmt: skip

# The tests most likely to catch a mutation run first (the suite's modules by name; the unit
# tests build apart), then every test.
CARGO_FIRST = (("--test", "suite", "--", "theorem1::", "bound15::", "run_path::", "batch::"),
               ("--lib",), ())  # fmt: skip
PYTEST_FIRST = ["tests/test_theorem1.py", "tests/test_bound15.py", "tests/test_reference_facts.py",
                "tests/test_presets.py", "tests/test_team.py"]  # fmt: skip


def copy_repo(dest: Path) -> None:
    """The tracked files of the checkout (and its untracked new files), plus the native module."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.split()  # fmt: skip
    for name in listed:
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    for so in (ROOT / "python" / "passwmr").glob("_core*.so"):
        shutil.copy2(so, dest / "python" / "passwmr" / so.name)


def apply(repo: Path, patches) -> None:
    for name, old, new in patches:
        path = repo / name
        text = path.read_text()
        if text.count(old) != 1:
            raise SystemExit(f"{name}: the patch's text occurs {text.count(old)} times: {old!r}")
        path.write_text(text.replace(old, new))


def restore(repo: Path, patches) -> None:
    for name, _, _ in patches:
        shutil.copy2(ROOT / name, repo / name)


def run(command, cwd: Path, env: dict, log) -> tuple[int, str]:
    """Run `command`, its output into the log; (exit status, output)."""
    log.write(f"$ {' '.join(command)}\n")
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    done.stdout += done.stderr
    log.write(done.stdout)
    log.flush()
    return done.returncode, done.stdout


def cargo_env(target: Path) -> dict:
    # a fast release profile: the catalogue rebuilds the core once per mutation
    return {**os.environ, "CARGO_TARGET_DIR": str(target), "CARGO_PROFILE_RELEASE_LTO": "false",
            "CARGO_PROFILE_RELEASE_CODEGEN_UNITS": "16",
            "CARGO_PROFILE_RELEASE_INCREMENTAL": "true"}  # fmt: skip


def cargo_stage(repo: Path, target: Path, log) -> str:
    """'caught by <targets>' if a cargo test fails, 'MISSED' if all pass, 'error' if it does not build."""
    env = cargo_env(target)
    base = ["cargo", "test", "-p", "passwmr-core", "--release"]
    for args in CARGO_FIRST:
        code, output = run([*base, *args], repo, env, log)
        if "could not compile" in output:
            return "error (build)"
        if code != 0:
            # the failing tests' modules (one per fact tested: tests/suite/main.rs), or "lib"
            failed = re.findall(r"^test (\w+)::\S* \.\.\. FAILED", output, re.M)
            names = ", ".join(dict.fromkeys(failed))
            return "caught by " + (names or "cargo test")
    return "MISSED"


def pytest_stage(repo: Path, log) -> str:
    env = {**os.environ, "PYTHONPATH": str(repo / "python")}
    base = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not crosscheck"]
    for files in [[f] for f in PYTEST_FIRST] + [["tests"]]:
        code, _ = run([*base, *files], repo, env, log)
        if code == 1:
            return "caught by " + Path(files[0]).name
        if code not in (0, 5):
            return f"error (pytest exit {code})"
    return "MISSED"


def rebuild_module(repo: Path, target: Path, log) -> bool:
    if run(["cargo", "build", "--release", "-p", "passwmr-python"], repo, cargo_env(target), log)[0]:
        return False
    (so,) = (repo / "python" / "passwmr").glob("_core*.so")
    shutil.copy2(target / "release" / "lib_core.so", so)
    return True


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="*", help="mutation names (default: all)")
    parser.add_argument("--stage", choices=["cargo", "pytest", "both"], default="both")
    parser.add_argument("--rebuild", action="store_true", help="pytest with the core patched too")
    parser.add_argument("--work", type=Path, help="work directory (default: a temporary one)")
    parser.add_argument("--out", type=Path, help="also write the table here")
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:28} {m.what}")
        return 0
    work = args.work or Path(tempfile.mkdtemp(prefix="passwmr-catalogue-"))
    repo, target = work / "repo", work / "target"
    if not repo.exists():
        repo.mkdir(parents=True)
        copy_repo(repo)
    rows = ["| mutation | what | cargo test | pytest -m 'not crosscheck' |", "|---|---|---|---|"]
    missed = 0
    with open(work / "catalogue.log", "a") as log:
        for m in chosen:
            start = time.monotonic()
            log.write(f"\n=== {m.name}: {m.what}\n")
            cargo = pytest = "-"
            if args.stage in ("cargo", "both"):
                apply(repo, m.core)
                try:
                    cargo = cargo_stage(repo, target, log)
                finally:
                    restore(repo, m.core)
            if args.stage in ("pytest", "both"):
                patches = m.reference + (m.core if args.rebuild else ())
                apply(repo, patches)
                try:
                    if args.rebuild and not rebuild_module(repo, target, log):
                        pytest = "error (module build)"
                    else:
                        pytest = pytest_stage(repo, log)
                finally:
                    restore(repo, patches)
                    if args.rebuild:
                        copy_repo(repo)  # the unpatched native module back
            missed += ("caught" not in cargo and cargo != "-") + ("caught" not in pytest and pytest != "-")
            rows.append(f"| {m.name} | {m.what} | {cargo} | {pytest} |")
            print(rows[-1], f"({time.monotonic() - start:.0f} s)", flush=True)
    table = "\n".join(rows)
    print(table)
    if args.out:
        args.out.write_text(table + "\n")
    print(f"work directory: {work} (log: catalogue.log)", file=sys.stderr)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
