#!/usr/bin/env python3
"""Keeps the first N features of an lfmcts dataset file (docs/nn.md, "Dataset file").

usage: dataset_columns.py IN OUT --features N

Writes OUT as the same dataset (version 1 or 2, every record, action, visits, Q and value as
they were) with only features f0 .. f(N-1): for example the paper's 62 of a file recorded with
output.features = "boundaries" (68), whose first 62 columns are the paper's features. OUT is
written through a temporary file and renamed, so it is never half-written. Exit 2, with one
line naming the problem, for a file that is not a dataset or an N outside [1, F].
"""
import os
import re
import sys


def fail(message):
    print(f"dataset_columns.py: {message}", file=sys.stderr)
    sys.exit(2)


def main(argv):
    if len(argv) != 4 or argv[2] != "--features":
        fail("usage: dataset_columns.py IN OUT --features N")
    source, target, n_text = argv[0], argv[1], argv[3]
    if not re.fullmatch(r"[1-9][0-9]*", n_text):
        fail(f"--features = {n_text}: allowed an integer >= 1")
    n = int(n_text)
    try:
        inp = open(source, encoding="utf-8", newline="")
    except OSError as e:
        fail(f"{source}: {e.strerror}")
    with inp:
        header = inp.readline().rstrip("\r\n")
        m = re.fullmatch(r"# lfmcts-dataset v([12]) features=([0-9]+) actions=([0-9]+)", header)
        if not m:
            fail(f"{source}:1: not an lfmcts dataset header: {header[:80]!r}")
        version, features, actions = int(m[1]), int(m[2]), int(m[3])
        if n > features:
            fail(f"--features = {n}: allowed 1 .. {features} (the file's features)")
        lines = [f"# lfmcts-dataset v{version} features={n} actions={actions}\n"]
        if version == 2:
            config = inp.readline()
            if not config.startswith("# config"):
                fail(f"{source}:2: expected the line '# config <JSON>'")
            lines.append(config.rstrip("\r\n") + "\n")
        columns = inp.readline().rstrip("\r\n").split(",")
        if columns[:features] != [f"f{i}" for i in range(features)]:
            fail(f"{source}: the column header does not start with f0 .. f{features - 1}")
        tmp = f"{target}.tmp-{os.getpid()}"
        try:
            with open(tmp, "w", encoding="utf-8", newline="") as out:
                out.writelines(lines)
                out.write(",".join(columns[:n] + columns[features:]) + "\n")
                width = len(columns)
                for k, line in enumerate(inp, start=len(lines) + 1):
                    fields = line.rstrip("\r\n").split(",")
                    if len(fields) != width:
                        raise ValueError(f"{source}:{k}: {len(fields)} fields, expected {width}")
                    out.write(",".join(fields[:n] + fields[features:]) + "\n")
            os.replace(tmp, target)
        except (OSError, ValueError) as e:
            if os.path.exists(tmp):
                os.remove(tmp)
            fail(str(e))


if __name__ == "__main__":
    main(sys.argv[1:])
