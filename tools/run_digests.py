"""Digests of every scenario's run (seed 0): what a refactor must leave unchanged, sample for sample.

Each scenario runs headless; the digest covers its ``estimates.csv``, ``trace.csv``, ``goals.json``,
``reaches.csv`` and its summary without the wall-clock measures (times, real-time factor, the safety
layer's cost). Write them before a change and check after it:

    python tools/run_digests.py -o /tmp/before.json          # on the code before the change
    python tools/run_digests.py --check /tmp/before.json     # after it: exit 1 naming what differs

``tests/test_runner.py`` keeps three scenarios' summaries (``tests/data/summaries_seed0.json``, written
with ``--summaries``) and compares every run with them.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.regression.stamps import comparable
from hair.runner import run_scenario
from hair.scenario import load_scenario, scenario_names

FILES = ("estimates.csv", "trace.csv", "goals.json", "reaches.csv")
SUMMARY_SCENARIOS = ("paper_test1", "two_hands", "assist")


def digest(name: str) -> dict[str, str]:
    with tempfile.TemporaryDirectory() as d:
        result = run_scenario(load_scenario(name), seed=0, out=d, record=False)
        out = {f: hashlib.sha256((Path(d) / f).read_bytes()).hexdigest()[:16] for f in FILES}
    out["summary"] = hashlib.sha256(json.dumps(comparable(result.summary), sort_keys=True).encode()).hexdigest()[:16]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", help="write the digests to this JSON file")
    parser.add_argument("--check", help="compare with digests written before; exit 1 if any differ")
    parser.add_argument("--summaries", action="store_true",
                        help=f"write tests/data/summaries_seed0.json ({', '.join(SUMMARY_SCENARIOS)})")
    args = parser.parse_args()
    if args.summaries:
        data = {n: comparable(run_scenario(load_scenario(n), seed=0, record=False).summary) for n in SUMMARY_SCENARIOS}
        (ROOT / "tests" / "data" / "summaries_seed0.json").write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        return 0
    names = scenario_names()
    digests = {}
    for k, name in enumerate(names):
        digests[name] = digest(name)
        print(f"[{k + 1}/{len(names)}] {name}", file=sys.stderr, flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(digests, indent=1) + "\n")
    if args.check:
        before = json.loads(Path(args.check).read_text())
        differ = {n: [f for f in d if before.get(n, {}).get(f) != d[f]] for n, d in digests.items()}
        differ = {n: f for n, f in differ.items() if f}
        for n, f in differ.items():
            print(f"{n}: {', '.join(f)} differ", file=sys.stderr)
        print(f"{len(digests) - len(differ)} of {len(digests)} scenarios unchanged")
        return 1 if differ else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
