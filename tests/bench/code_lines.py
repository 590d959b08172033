#!/usr/bin/env python3
"""The code a control step runs through, in 64-byte cache lines.

    code_lines.py SHORT.cg LONG.cg STEPS

SHORT.cg and LONG.cg are callgrind files of two runs that differ only in
their number of control steps (STEPS apart), written with --dump-instr=yes
--compress-pos=no --compress-strings=no (instructions_per_step.sh --lines).
An instruction whose count grows by at least STEPS between the two runs
runs (on average) at least once a step; the distinct 64-byte lines that
hold such instructions are the code every step runs through, which the
first-level instruction cache would have to hold from one step to the
next. Prints their number and size in total and per object (executable or
shared library). Addresses are the objects' own (valgrind's), which keeps
each line's place within its object: the count is the same whatever address
the loader picked.
"""
import collections
import sys

LINE = 64


def counts(path):
    """{(object, address): instructions executed there} of one callgrind file."""
    got = collections.Counter()
    obj = None
    after_call = False
    with open(path) as f:
        for line in f:
            if line.startswith("ob="):
                obj = line[3:].strip()
            elif line.startswith("calls="):
                after_call = True  # the next cost line is the call's inclusive cost
            elif line.startswith("0x"):
                if after_call:
                    after_call = False
                    continue
                parts = line.split()
                got[(obj, int(parts[0], 16))] += int(parts[2])
    return got


def main(argv):
    if len(argv) != 4:
        sys.exit("usage: code_lines.py SHORT.cg LONG.cg STEPS")
    short, long_, steps = counts(argv[1]), counts(argv[2]), int(argv[3])
    if steps <= 0:
        sys.exit("code_lines.py: STEPS must be positive")
    lines = collections.defaultdict(set)
    for (obj, addr), n in long_.items():
        if n - short.get((obj, addr), 0) >= steps:
            lines[obj].add(addr // LINE)
    total = sum(len(s) for s in lines.values())
    print(f"code run at least once a control step: {total} lines of {LINE} bytes ({total * LINE / 1024:.1f} KB)")
    for obj in sorted(lines, key=lambda o: -len(lines[o])):
        print(f"  {len(lines[obj]):5d} lines  {obj.rsplit('/', 1)[-1]}")


if __name__ == "__main__":
    main(sys.argv)
