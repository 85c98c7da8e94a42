#!/usr/bin/env python3
"""Compares two tcpcal-bench output folders, e.g. a baseline binary's and a
new one's after the README's "A full run" commands (each with its own
--out). For every SUBCOMMAND.json in OLD:

- accuracy, sweep, generate (seeded: the same runs give the same numbers):
  the same keys in the same order, every string and bool equal, every number
  equal to within REL (default 1e-12 relative; 0 asks for exact), except
  the wall-clock figures (keys holding "seconds");
- speed, load (timings): the same keys and value types, numbers not
  compared.

SUBCOMMAND.json files are found in OLD and its subfolders (generate writes
into its own --out). Files the generate run wrote (NAME.csv, NAME.truth.json) are compared byte
for byte. Paths that contain the output folder are compared with it
replaced. Prints each difference; exit status 1 when there is one.

usage: compare_reports.py OLD_DIR NEW_DIR [--rel REL]
"""
import argparse
import json
import os
import sys

DETERMINISTIC = ["accuracy", "sweep", "generate"]
TIMED = ["speed", "load"]


def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class Comparer:
    def __init__(self, old_dir, new_dir, rel):
        self.old_dir, self.new_dir, self.rel = old_dir, new_dir, rel
        self.differences = 0

    def report(self, where, what):
        self.differences += 1
        if self.differences <= 50:
            print(f"{where}: {what}")

    def strings_equal(self, a, b):
        return a == b or a.replace(self.old_dir, "@") == b.replace(
            self.new_dir, "@")

    def compare(self, where, a, b, numbers):
        if isinstance(a, dict) and isinstance(b, dict):
            if list(a) != list(b):
                self.report(where, f"keys {list(a)} != {list(b)}")
            for k in a:
                if k in b:
                    timing = "seconds" in k
                    self.compare(f"{where}.{k}", a[k], b[k],
                                 numbers and not timing)
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                self.report(where, f"{len(a)} items != {len(b)}")
            for i, (x, y) in enumerate(zip(a, b)):
                self.compare(f"{where}[{i}]", x, y, numbers)
        elif is_number(a) and is_number(b):
            if not numbers:
                return
            scale = max(abs(a), abs(b))
            if abs(a - b) > self.rel * scale or (self.rel == 0 and a != b):
                self.report(where, f"{a!r} != {b!r}")
        elif a is None or b is None:
            # A figure that could not be measured (null) stays unmeasured;
            # for timed runs either may be missing.
            if (a is None) != (b is None) and numbers:
                self.report(where, f"{a!r} != {b!r}")
        elif type(a) != type(b):
            self.report(where, f"{type(a).__name__} != {type(b).__name__}")
        elif isinstance(a, str):
            if numbers and not self.strings_equal(a, b):
                self.report(where, f"{a!r} != {b!r}")
        elif a != b and numbers:
            self.report(where, f"{a!r} != {b!r}")

    def files(self, name):
        a, b = (os.path.join(d, name) for d in (self.old_dir, self.new_dir))
        with open(a, "rb") as f, open(b, "rb") as g:
            if f.read() != g.read():
                self.report(name, "files differ")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--rel", type=float, default=1e-12)
    args = parser.parse_args()
    c = Comparer(os.path.normpath(args.old), os.path.normpath(args.new),
                 args.rel)
    compared = []
    for root, _, names in sorted(os.walk(args.old)):
        for name in sorted(names):
            rel = os.path.relpath(os.path.join(root, name), args.old)
            if not os.path.exists(os.path.join(args.new, rel)):
                c.report(rel, "missing in " + args.new)
                continue
            sub = name[:-len(".json")]
            if sub in DETERMINISTIC + TIMED:
                with open(os.path.join(args.old, rel)) as f:
                    a = json.load(f)
                with open(os.path.join(args.new, rel)) as f:
                    b = json.load(f)
                c.compare(sub, a, b, sub in DETERMINISTIC)
                compared.append(rel)
            elif name.endswith(".csv") or name.endswith(".truth.json"):
                c.files(rel)
                compared.append(rel)
    print(f"compared {', '.join(compared)}: {c.differences} difference(s)")
    return 1 if c.differences else 0


if __name__ == "__main__":
    sys.exit(main())
