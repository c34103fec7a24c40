#!/usr/bin/env python3
"""Sizes of the Rust sources outside their tests: lines per module and the functions over a limit.

    scripts/code-size.py [--limit 150] [--modules 800] [DIR ...]    (default DIR: src)

Test code is left out: a `#[cfg(test)]` item (usually `mod tests { ... }`) and everything in it.
Braces inside strings, chars and comments are skipped, so the counts are exact for rustfmt'd code.
"""
import argparse, os, re, sys

FN = re.compile(r'^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?(extern\s+"C"\s+)?fn\s+(\w+)')


def code_only(text):
    """The text with string, char and comment contents blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2); j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c == 'r' and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i-1].isalnum() or text[i-1] == '_')):
            m = re.match(r'r(#*)"', text[i:]); end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0))); j = n if j < 0 else j + len(end)
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == '\\' else 1
            out.append(re.sub(r'[^\n]', ' ', text[i:j + 1])); i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]) or c == "'" and text.startswith("'\\u{", i):
            j = text.find("'", i + 1 if text[i+1] != '\\' else i + 2)
            out.append(' ' * (j + 1 - i)); i = j + 1
        else:
            out.append(c); i += 1
    return ''.join(out)


def block_end(lines, start):
    """Index of the line that closes the first block opened at or after `start`."""
    depth, opened = 0, False
    for k in range(start, len(lines)):
        for ch in lines[k]:
            if ch == '{':
                depth += 1; opened = True
            elif ch == '}':
                depth -= 1
                if opened and depth == 0:
                    return k
        if not opened and lines[k].rstrip().endswith(';'):
            return k  # a declaration without a body
    return len(lines) - 1


def measure(path):
    lines = code_only(open(path, encoding='utf-8').read()).split('\n')
    test = [False] * len(lines)
    k = 0
    while k < len(lines):
        if lines[k].strip().startswith('#[cfg(test)]'):
            e = block_end(lines, k + 1)
            for j in range(k, e + 1):
                test[j] = True
            k = e + 1
        else:
            k += 1
    fns = []
    for k, line in enumerate(lines):
        m = FN.match(line)
        if m and not test[k]:
            e = block_end(lines, k)
            fns.append((m.group(6), k + 1, e - k + 1))
    return len(lines) - sum(test) - (1 if lines and lines[-1] == '' else 0), fns


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--limit', type=int, default=150)
    ap.add_argument('--modules', type=int, default=800)
    ap.add_argument('dirs', nargs='*', default=['src'])
    a = ap.parse_args()
    files = sorted(os.path.join(d, f) for top in a.dirs for d, _, fs in os.walk(top) for f in fs if f.endswith('.rs'))
    big, long_fns, total = [], [], 0
    for f in files:
        n, fns = measure(f)
        total += n
        if n > a.modules:
            big.append((n, f))
        long_fns += [(length, f'{f}:{line} {name}') for name, line, length in fns if length > a.limit]
    print(f'{len(files)} files, {total} lines outside tests')
    print(f'modules over {a.modules} lines outside tests: {len(big)}')
    for n, f in sorted(big, reverse=True):
        print(f'  {n:6d} {f}')
    print(f'functions over {a.limit} lines: {len(long_fns)}')
    for n, f in sorted(long_fns, reverse=True):
        print(f'  {n:6d} {f}')


if __name__ == '__main__':
    sys.exit(main())
