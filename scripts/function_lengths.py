#!/usr/bin/env python3
"""Lengths of the C++ function bodies under the given folders (issue: no function in libs/
over ~120 lines).

  scripts/function_lengths.py libs            # the 15 longest: lines  file:line  signature
  scripts/function_lengths.py libs --top 40
  scripts/function_lengths.py libs --max 120  # exit 1 when one is longer (lists those)

A function is a brace block whose head (the text since the previous ';', '{' or '}') ends
in ')' plus qualifiers (const, noexcept, override, -> type, ...), at namespace scope or in
a class body; namespaces, classes, structs and enums are looked into, function bodies are
not (a lambda counts toward its function). Comments and string / character literals are
blanked first. Lines run from the signature's first line to the closing brace. A
heuristic, not a parser: constructors with brace-initialized members and macros that
open blocks can be missed.
"""
import argparse
import os
import re
import sys

EXTENSIONS = ('.cpp', '.cc', '.h', '.hpp')
CONTAINER = re.compile(r'^(template\s*<.*>\s*)?(namespace|class|struct|union|enum)\b|^extern\s*"C"', re.S)
FUNCTION_END = re.compile(r'\)\s*(const|noexcept(\s*\([^)]*\))?|override|final|mutable|&&?|\s)*(->[^{;]*)?$', re.S)
NOT_FUNCTION = re.compile(r'^(if|for|while|switch|catch|do|else)\b|=\s*\[|\breturn\b')


def blank_comments_and_literals(text):
    """Comments, strings and character literals -> spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = ')' + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c in '"\'':
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(' ')
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            j = min(j + 1, n)
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(path):
    """(lines, first line, signature) of each function body in the file."""
    raw = open(path, errors='replace').read()
    text = blank_comments_and_literals(raw)
    # Preprocessor lines (and their continuations) are not code heads.
    text = re.sub(r'^[ \t]*#(?:[^\n]*\\\n)*[^\n]*', lambda m: re.sub(r'[^\n]', ' ', m.group(0)), text, flags=re.M)
    raw_lines = raw.split('\n')
    found = []
    head_start = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in ';}':
            head_start = i + 1
        elif c == '{':
            head = text[head_start:i].strip()
            if CONTAINER.match(head):
                head_start = i + 1
            else:
                # Skip the block; it is a function body when its head looks like one.
                depth, j = 1, i + 1
                while j < n and depth:
                    depth += {'{': 1, '}': -1}.get(text[j], 0)
                    j += 1
                if head and FUNCTION_END.search(head) and not NOT_FUNCTION.search(head):
                    lead = len(text[head_start:i]) - len(text[head_start:i].lstrip())
                    first = text.count('\n', 0, head_start + lead) + 1
                    last = text.count('\n', 0, j - 1) + 1
                    sig = raw_lines[first - 1].strip()
                    found.append((last - first + 1, first, sig))
                i = j
                head_start = j
                continue
        i += 1
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('roots', nargs='+', help='folders (or files) to scan')
    ap.add_argument('--top', type=int, default=15, help='how many to list (default 15)')
    ap.add_argument('--max', type=int, help='exit 1 when a function has more lines than this')
    a = ap.parse_args()
    rows = []
    for root in a.roots:
        paths = [root] if os.path.isfile(root) else [
            os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith(EXTENSIONS)]
        for p in sorted(paths):
            rows += [(lines, p, first, sig) for lines, first, sig in functions(p)]
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    shown = [r for r in rows if a.max is not None and r[0] > a.max] if a.max is not None else rows[:a.top]
    for lines, p, first, sig in shown:
        print(f'{lines:5d}  {p}:{first}  {sig[:90]}')
    if a.max is not None:
        print(f'{len(shown)} of {len(rows)} functions over {a.max} lines', file=sys.stderr)
        return 1 if shown else 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
