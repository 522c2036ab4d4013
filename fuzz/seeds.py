#!/usr/bin/env python3
"""Seed corpora of the `run`, `sweep` and `tune` fuzz targets, made from the shipped scenarios.

Each seed is a scenario of at most MAX_BYTES (includes inlined) shortened to a tiny
simulation, so that the targets (which only simulate a study whose work fits their budget) run
it rather than skip it:

* every `use "FILE"` is replaced by the file's text (once per file), since the targets resolve
  includes in an empty directory;
* every `simulate END step STEP` becomes `simulate E s step S`, E the latest event time of the
  file plus 0.2 s, at least 0.5 s, and S the step coarsened to at most 50 steps a run; a plot's
  time range (`from 0 s to 20 s`) is dropped;
* a sweep's `vary P from A to B step C` becomes `vary P in [A, B]`, and a list keeps its first
  two values;
* a tune's `study S` becomes `study S case C`, C the first case of S, so that one case is tuned;
* as the scenarios have one file of tunes, every sweep of an isolated-unit study is also
  written as a tune (`compute M, ...` → `minimize M`, its plots dropped, `in [A, B]` → `from A
  to B`), and every tune as a sweep of its objective and constrained metrics at its bounds (the
  scenarios' sweeps compute eigenvalue metrics only).

Usage: fuzz/seeds.py [OUT]   (default: fuzz/corpus; writes OUT/run, OUT/sweep, OUT/tune)
"""

import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"

# Larger files (the São Miguel grid, 31 kB and more) are networks far past the targets' budget:
# their check alone takes a third of a second in the instrumented build.
MAX_BYTES = 16_000
USE = re.compile(r'^\s*use\s+"([^"]+)"\s*$', re.M)
SIMULATE = re.compile(r"\bsimulate\s+[0-9.eE+-]+\s*(?:ms|s|min)\s+step\s+([0-9.eE+-]+\s*(?:ms|s))")
EVENT_TIME = re.compile(r"\bat\s+([0-9.]+)\s*(ms|s)\b")
RANGE_STEP = re.compile(r"^(\s*vary\s+\S+\s+)from\s+(.+?)\s+to\s+(.+?)\s+step\s+.+$", re.M)
LIST = re.compile(r"^(\s*vary\s+\S+\s+)in\s+\[([^\]]*)\]", re.M)
PLOT_RANGE = re.compile(r"^(?!\s*vary\b)(.*?)\s*\bfrom\s+[0-9.]+\s*(?:ms|s)\s+to\s+[0-9.]+\s*(?:ms|s)", re.M)
BLOCK = re.compile(r"^(sweep|tune)\s+(\w+)\s*\{(.*?)^\}", re.M | re.S)


def inline(path, seen):
    """The file's text with its `use` statements replaced by the files they name."""
    path = path.resolve()
    if path in seen:
        return ""
    seen.add(path)
    text = path.read_text()
    return USE.sub(lambda m: inline(path.parent / m.group(1), seen), text)


def shorten(text):
    times = [float(v) / (1000.0 if u == "ms" else 1.0) for v, u in EVENT_TIME.findall(text)]
    end = max([0.5] + [t + 0.2 for t in times])
    text = PLOT_RANGE.sub(r"\1", text)
    return SIMULATE.sub(lambda m: f"simulate {end:g} s step {max(seconds(m.group(1)), end / 50):g} s", text)


def seconds(q):
    v, u = re.fullmatch(r"([0-9.eE+-]+)\s*(ms|s)", q.strip()).groups()
    return float(v) / (1000.0 if u == "ms" else 1.0)


def first_case(text, study):
    m = re.search(r"^study\s+" + re.escape(study) + r"\s*\{(.*?)^\}", text, re.M | re.S)
    c = m and re.search(r"^\s*case\s+(\w+)", m.group(1), re.M)
    return c.group(1) if c else None


def small_sweep(body):
    body = RANGE_STEP.sub(lambda m: f"{m.group(1)}in [{m.group(2)}, {m.group(3)}]", body)
    return LIST.sub(lambda m: f"{m.group(1)}in [{', '.join(x.strip() for x in m.group(2).split(',')[:2])}]", body)


def one_case_tune(text, body):
    def target(m):
        case = first_case(text, m.group(2))
        return f"{m.group(1)}study {m.group(2)} case {case}" if case else m.group(0)

    return re.sub(r"^(\s*)study\s+(\w+)\s*$", target, body, flags=re.M)


def as_tune(text, body):
    body = small_sweep(body)
    body = re.sub(r"^\s*plot\s.*$\n?", "", body, flags=re.M)
    body = re.sub(r"^(\s*)compute\s+([^,\n]+).*$", r"\1minimize \2", body, flags=re.M)
    body = LIST.sub(lambda m: f"{m.group(1)}from {' to '.join(x.strip() for x in m.group(2).split(',')[:2])}", body)
    return one_case_tune(text, re.sub(r"^(\s*study\s+\w+)\s+case\s+\w+", r"\1", body, flags=re.M))


def as_sweep(text, body):
    metrics = re.findall(r"^\s*(?:minimize|subject_to)\s+(\S+)", body, re.M)
    body = re.sub(r"^\s*subject_to\s.*$\n?", "", body, flags=re.M)
    body = re.sub(r"^(\s*)minimize\s.*$", lambda m: f"{m.group(1)}compute {', '.join(metrics)}", body, flags=re.M)
    body = re.sub(r"^(\s*vary\s+\S+\s+)from\s+(.+?)\s+to\s+(.+?)\s*$", r"\1in [\2, \3]", body, flags=re.M)
    return one_case_tune(text, body)


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "fuzz" / "corpus"
    for d in ("run", "sweep", "tune"):
        (out / d).mkdir(parents=True, exist_ok=True)
    counts = {"run": 0, "sweep": 0, "tune": 0}
    for path in sorted(SCENARIOS.rglob("*.study")):
        name = ".".join(path.relative_to(SCENARIOS).with_suffix("").parts)
        text = inline(path, set())
        if len(text) > MAX_BYTES:
            continue
        text = shorten(text)
        blocks = list(BLOCK.finditer(text))

        def rewrite(kind_of):
            def f(m):
                return kind_of(m.group(1), m.group(2), m.group(3))

            return BLOCK.sub(f, text)

        run = BLOCK.sub("", text)
        (out / "run" / f"{name}.study").write_text(run)
        counts["run"] += 1
        if any(b.group(1) == "sweep" for b in blocks):
            sweeps = rewrite(lambda k, n, b: f"sweep {n} {{{small_sweep(b)}}}" if k == "sweep" else "")
            (out / "sweep" / f"{name}.study").write_text(sweeps)
            counts["sweep"] += 1
        # A tune of a network study is refused (not implemented): only isolated units.
        if any(b.group(1) == "sweep" for b in blocks) and "dispatch" not in text:
            tunes = rewrite(lambda k, n, b: f"tune {n} {{{as_tune(text, b)}}}" if k == "sweep" else "")
            (out / "tune" / f"{name}.from_sweep.study").write_text(tunes)
            counts["tune"] += 1
        if any(b.group(1) == "tune" for b in blocks):
            sweeps = rewrite(lambda k, n, b: f"sweep {n} {{{as_sweep(text, b)}}}" if k == "tune" else "")
            (out / "sweep" / f"{name}.from_tune.study").write_text(sweeps)
            counts["sweep"] += 1
            tunes = rewrite(lambda k, n, b: f"tune {n} {{{one_case_tune(text, b)}}}" if k == "tune" else "")
            (out / "tune" / f"{name}.study").write_text(tunes)
            counts["tune"] += 1
    print(", ".join(f"{n} {k} seeds" for k, n in counts.items()), "in", out)


if __name__ == "__main__":
    main()
