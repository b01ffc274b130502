#!/usr/bin/env bash
# A seeded random sample of the core mutants (.cargo/mutants.toml), run by cargo-mutants.
#
#   paper-checks/mutants/sample.sh SEED N [--list]
#   paper-checks/mutants/sample.sh @FILE   (run the mutants named in FILE, one per line)
#
# Lists every mutant (`cargo mutants --list --json`), groups them by mutation site and draws N
# sites uniformly with a shuffle seeded by SEED; for each site one of its variants is drawn
# (seeded too). A site is one operator or one "replace <fn> with <value>" of one function: the
# return-value replacements of a function are one site, since cargo-mutants generates up to a
# thousand of them for a tuple of matrices (almost all unviable) and they would otherwise crowd
# out everything else. The drawn mutants are written to mutants.out/sample-SEED-N.txt and run
# in a scratch copy of the tree; `--list` only prints them.
#
# Why not `cargo mutants --re NAME...`: cargo-mutants 27.1 lets every "delete field … from
# struct … expression" mutant (15 here, in src/lmi/) through `--re`, `--exclude-re` and `--file`,
# so each sample would run those 15 as well. This script therefore applies each drawn mutant's
# own diff (from `cargo mutants --list --json`) itself and classifies it as cargo-mutants does:
# the build fails → unviable; the core tests (additional_cargo_test_args of
# .cargo/mutants.toml, profile `mutants`) fail → caught, pass → missed, exceed the time limit →
# timeout. The scratch copy ($MUTANTS_SCRATCH, default /tmp/qsr-mutants-scratch) keeps its
# target/ between runs, so only the library and the test binaries are rebuilt per mutant.
#
# Results: mutants.samples/SEED-N/{sample,caught,missed,unviable,timeout}.txt and times.tsv.
set -euo pipefail
if [[ ${1:-} == @* ]]; then
    names=$(realpath "${1#@}")
    seed=named
    n=$(wc -l <"$names")
    shift
elif [[ $# -ge 2 ]]; then
    names=
    seed=$1
    n=$2
    shift 2
else
    echo "usage: $0 SEED N [--list] | $0 @FILE" >&2
    exit 2
fi
list_only=0
if [[ ${1:-} == --list ]]; then
    list_only=1
    shift
fi
cd "$(git rev-parse --show-toplevel)"
out=mutants.samples/$seed-$n
mkdir -p "$out"
sample=$out/sample.txt
cargo mutants --list --json >"$out/all.json"
if [[ -n $names ]]; then
    cp "$names" "$sample"
else
python3 -c '
import json, random, re, sys
seed, n = int(sys.argv[1]), int(sys.argv[2])
sites = {}
for m in json.load(sys.stdin):
    if m["genre"] == "FnValue":
        f = m["function"]
        key = (m["file"], "%06d" % f["span"]["start"]["line"], f["function_name"], "FnValue")
    else:
        key = (m["file"], "%06d" % m["span"]["start"]["line"], "%04d" % m["span"]["start"]["column"], m["name"].split(": ", 1)[1].split(" in ")[0])
    sites.setdefault(key, []).append(m["name"])
keys = sorted(sites)
rng = random.Random(seed)
rng.shuffle(keys)
for k in keys[:n]:
    print(rng.choice(sorted(sites[k])))
print(f"{len(sites)} sites", file=sys.stderr)
' "$seed" "$n" <"$out/all.json" >"$sample"
fi
echo "sample of $(wc -l <"$sample") mutants in $sample" >&2
if [[ $list_only == 1 ]]; then
    cat "$sample"
    exit 0
fi
scratch=${MUTANTS_SCRATCH:-/tmp/qsr-mutants-scratch}
mkdir -p "$scratch"
# Sync the sources (tracked and untracked, not ignored; extracted with fresh mtimes so that
# cargo sees them as changed); target/ is copied only the first time.
rm -rf "$scratch/src" "$scratch/tests"
git ls-files -co --exclude-standard -z | tar --null -T - -cf - | tar -xmf - -C "$scratch"
rm -rf "$scratch/mutants.samples"
[[ -d $scratch/target ]] || cp -a target "$scratch/target"
mapfile -t test_args < <(python3 -c '
import tomllib
c = tomllib.load(open(".cargo/mutants.toml", "rb"))
args = ["--profile", c.get("profile", "dev")]
if c.get("no_default_features"):
    args.append("--no-default-features")
if c.get("features"):
    args += ["--features", ",".join(c["features"])]
print("\n".join(args + c.get("additional_cargo_test_args", [])))
')
limit=${MUTANTS_TEST_TIMEOUT:-300}
# The tests of a mutant run under cargo-nextest when it is installed: it stops at the first
# failing test (a caught mutant costs the tests up to its first failure, not the whole core
# binary, where libtest would finish every test of the binary first). MUTANTS_TEST_TOOL=cargo
# runs them with `cargo test` instead. Same profile, features and targets either way.
if [[ ${MUTANTS_TEST_TOOL:-nextest} == nextest ]] && cargo nextest --version >/dev/null 2>&1; then
    run_tests=(cargo nextest run --fail-fast --cargo-quiet "${test_args[@]/#--profile/--cargo-profile}")
else
    run_tests=(cargo test -q "${test_args[@]}")
fi
cd "$scratch"
: >"$OLDPWD/$out/times.tsv"
for f in caught missed unviable timeout; do : >"$OLDPWD/$out/$f.txt"; done
echo "baseline: cargo test ${test_args[*]}" >&2
cargo test -q "${test_args[@]}" >"$OLDPWD/$out/baseline.log" 2>&1 || {
    echo "baseline tests fail: see $out/baseline.log" >&2
    exit 1
}
i=0
while IFS= read -r name; do
    i=$((i + 1))
    python3 -c '
import json, sys
for m in json.load(open(sys.argv[1])):
    if m["name"] == sys.argv[2]:
        open(sys.argv[3], "w").write(m["diff"]); print(m["file"])
' "$OLDPWD/$out/all.json" "$name" "$scratch/.mutant.diff" >"$scratch/.mutant.file"
    file=$(cat "$scratch/.mutant.file")
    patch -s -p0 "$file" <"$scratch/.mutant.diff"
    start=$(date +%s)
    if ! timeout "$limit" cargo test -q --no-run "${test_args[@]}" >"$scratch/.build.log" 2>&1; then
        result=unviable
    else
        rc=0
        timeout -k 10 "$limit" "${run_tests[@]}" >"$scratch/.test.log" 2>&1 || rc=$?
        case $rc in
        0) result=missed ;;
        124) result=timeout ;;
        *) result=caught ;;
        esac
    fi
    patch -s -R -p0 "$file" <"$scratch/.mutant.diff"
    secs=$(($(date +%s) - start))
    echo "$name" >>"$OLDPWD/$out/$result.txt"
    printf '%s\t%s\t%s\n' "$secs" "$result" "$name" >>"$OLDPWD/$out/times.tsv"
    echo "[$i/$n] $result (${secs}s) $name" >&2
done <"$OLDPWD/$sample"
cd "$OLDPWD"
for f in caught missed unviable timeout; do
    printf '%s %s\n' "$(wc -l <"$out/$f.txt")" "$f"
done
