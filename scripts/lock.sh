#!/usr/bin/env bash
# Regenerate requirements.txt (the full pinned lock) from requirements.in.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
report=$(mktemp)
.venv/bin/python -m pip install --quiet --dry-run --ignore-installed --report "$report" \
  -r requirements.in 2> >(grep -v "is ignored: it is neither" >&2)
.venv/bin/python - "$report" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
pins = set()
for item in r["install"]:
    name, version = item["metadata"]["name"], item["metadata"]["version"]
    if name.lower() == "torch":
        version = version.split("+")[0]  # the CPU file on disk is 2.13.0+cpu
    pins.add(f"{name}=={version}")
head = ("# Pinned lock of requirements.in (pip install --dry-run --report on Python 3.11, x86_64).\n"
        "# Regenerate with scripts/lock.sh after editing requirements.in.\n")
open("requirements.txt", "w").write(head + "\n".join(sorted(pins, key=str.lower)) + "\n")
print(f"requirements.txt: {len(pins)} pins")
PY
rm -f "$report"
