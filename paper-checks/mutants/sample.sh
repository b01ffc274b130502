#!/usr/bin/env bash
# A seeded random sample of the core mutants (.cargo/mutants.toml), run by cargo-mutants.
#
#   paper-checks/mutants/sample.sh SEED N [--list] [extra cargo-mutants args...]
#
# Lists every mutant (`cargo mutants --list --json`), groups them by mutation site and draws N
# sites uniformly with a shuffle seeded by SEED; for each site one of its variants is drawn
# (seeded too). A site is one operator or one "replace <fn> with <value>" of one function: the
# return-value replacements of a function are one site, since cargo-mutants generates up to a
# thousand of them for a tuple of matrices (almost all unviable) and they would otherwise crowd
# out everything else. The drawn mutants are written to mutants.out/sample-SEED-N.txt and run
# with one exact `--re` each; `--list` only prints them.
#
# Results: mutants.out/{caught,missed,unviable,timeout}.txt (cargo-mutants' own output).
set -euo pipefail
if [[ $# -lt 2 ]]; then
    echo "usage: $0 SEED N [--list] [cargo-mutants args...]" >&2
    exit 2
fi
seed=$1
n=$2
shift 2
list_only=0
if [[ ${1:-} == --list ]]; then
    list_only=1
    shift
fi
cd "$(git rev-parse --show-toplevel)"
mkdir -p mutants.out
sample=mutants.out/sample-$seed-$n.txt
cargo mutants --list --json | python3 -c '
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
' "$seed" "$n" >"$sample"
echo "sample of $(wc -l <"$sample") mutants in $sample" >&2
if [[ $list_only == 1 ]]; then
    cat "$sample"
    exit 0
fi
args=()
while IFS= read -r name; do
    # Exact match: escape the regex metacharacters of the name.
    esc=$(printf '%s' "$name" | sed -e 's/[][\.*^$(){}+?|\\/]/\\&/g')
    args+=(--re "^${esc}\$")
done <"$sample"
exec cargo mutants --no-shuffle "${args[@]}" "$@"
