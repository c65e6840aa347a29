#!/usr/bin/env bash
# Every vector a spec names in backticks exists in the vector set, and every vector of the set is
# named by a spec: the specs' §Conformance tables and the set cannot drift apart.
set -euo pipefail
specs=$1 vectors=$2
named=$(grep -ohE '`(mvd|dllo)-[a-z0-9-]+`' "$specs"/*.md | tr -d '`' | sort -u)
listed=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("\n".join(d["positive"]+d["negative"]))' \
  "$vectors/index.json" | sort -u)
status=0
for v in $(comm -23 <(echo "$named") <(echo "$listed")); do echo "a spec names $v, which is not a vector" >&2; status=1; done
for v in $(comm -13 <(echo "$named") <(echo "$listed")); do echo "no spec names the vector $v" >&2; status=1; done
((status == 0)) && echo "$(echo "$named" | wc -l) vectors named by the specs, all in the set"
exit $status
