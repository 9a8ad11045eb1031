#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# The README's code examples are files the tests build and run (examples/embed/quickstart.cpp,
# examples/python/quickstart.py, examples/ik/fox_leg_and_head.json). --check (a ctest test) fails when a README block differs from
# its file; --write copies the files into the README. A block is the first fenced block after the
# line that names its file in backticks.
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLES = ['examples/embed/quickstart.cpp', 'examples/python/quickstart.py', 'examples/ik/fox_leg_and_head.json']


def blocks(lines):
    """(path, first line, end line) of each example block: lines[first:end] is its body."""
    found = []
    for path in EXAMPLES:
        named = next((i for i, l in enumerate(lines) if f'`{path}`' in l), None)
        if named is None:
            sys.exit(f'readme_examples: README.md: no line names `{path}`')
        fence = next((i for i in range(named + 1, len(lines)) if lines[i].startswith('```')), None)
        end = None if fence is None else next((i for i in range(fence + 1, len(lines)) if lines[i].startswith('```')), None)
        if end is None:
            sys.exit(f'readme_examples: README.md: no fenced block after the line naming `{path}`')
        found.append((path, fence + 1, end))
    return found


def main():
    readme = ROOT / 'README.md'
    lines = readme.read_text(encoding='utf-8').split('\n')
    write = '--write' in sys.argv[1:]
    bad = 0
    for path, first, end in reversed(blocks(lines)):
        body = (ROOT / path).read_text(encoding='utf-8').rstrip('\n').split('\n')
        if lines[first:end] != body:
            if write:
                lines[first:end] = body
            else:
                print(f'readme_examples: README.md lines {first + 1}-{end}: differ from {path} '
                      f'(run scripts/readme_examples.py --write)', file=sys.stderr)
                bad = 1
    if write:
        readme.write_text('\n'.join(lines), encoding='utf-8')
    return bad


if __name__ == '__main__':
    sys.exit(main())
