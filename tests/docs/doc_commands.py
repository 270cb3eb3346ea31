#!/usr/bin/env python3
"""Every command printed in README.md, docs/results.md and recipes/README.md names things that exist.

Usage: doc_commands.py SOURCE_DIR NGDF_BINARY

A command is a code span or a line of a fenced block that runs `ngdf` (`build/apps/ngdf`,
`mpirun ... ngdf`), a script under scripts/, or names a recipe. `<kind>` expands to bottle,
bowl and mug, `{a,b}` to each choice. Checked:
  - every recipes/*.yaml and scripts/* path it names exists;
  - the ngdf subcommand is one the binary lists in `ngdf --help`;
  - every --flag is in the subcommand's `--help` (or the common options);
  - a `run`/`status` command on a real recipe resolves, with its --set keys, through
    `ngdf status RECIPE --workdir SCRATCH --set ...` (exit 0 or 3: fresh or not; 2 is a bad
    recipe or key). Placeholders (RECIPE, DIR, ...) skip that step.
Prints each problem with its file and line and exits 1 if there is any.
"""
import itertools
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

DOCS = ["README.md", "docs/results.md", "recipes/README.md"]
KINDS = ["bottle", "bowl", "mug"]


def spans(path):
    """(line, text) of every inline code span and fenced-block line of a markdown file."""
    out = []
    lines = open(path, encoding="utf-8").read().split("\n")
    fenced = False
    block = []
    paragraph = []  # (line number, text) of the current paragraph, for spans that wrap

    def flush_paragraph():
        if not paragraph:
            return
        text = " ".join(t.strip() for _, t in paragraph)
        offsets = []
        for n, t in paragraph:
            offsets.extend([n] * (len(t.strip()) + 1))
        for m in re.finditer(r"`([^`]+)`", text):
            out.append((offsets[min(m.start(), len(offsets) - 1)], m.group(1)))
        paragraph.clear()

    for number, line in enumerate(lines, 1):
        if line.strip().startswith("```"):
            flush_paragraph()
            fenced = not fenced
            continue
        if fenced:
            block.append((number, line))
            if not line.rstrip().endswith("\\"):
                text = " ".join(t.rstrip().rstrip("\\") for _, t in block)
                out.append((block[0][0], text))
                block = []
            continue
        if not line.strip():
            flush_paragraph()
        else:
            paragraph.append((number, line))
    flush_paragraph()
    return out


def expand(text):
    """<kind> and {a,b,c} expansions of one command."""
    texts = [text.replace("<kind>", k) for k in KINDS] if "<kind>" in text else [text]
    result = []
    for t in texts:
        parts = re.split(r"(\{[^{}\s]*,[^{}\s]*\})", t)
        choices = [p[1:-1].split(",") if p.startswith("{") and "," in p else [p] for p in parts]
        for combination in itertools.product(*choices):
            result.append("".join(combination))
    return result


def is_placeholder(word):
    return bool(re.fullmatch(r"[A-Z][A-Z0-9_./-]*", word)) or "..." in word or "<" in word


class Checker:
    def __init__(self, root, ngdf):
        self.root = root
        self.ngdf = ngdf
        self.help = {}
        self.problems = []
        top = self.run([ngdf, "--help"])[1]
        self.commands = set(re.findall(r"^  ([a-z][a-z-]*|--version)\b", top, re.M))
        self.common = set(re.findall(r"(--[a-z][a-z-]*)", top.split("commands:")[-1]))
        self.scratch = tempfile.mkdtemp(prefix="ngdf_doc_commands_")

    def run(self, argv):
        p = subprocess.run(argv, cwd=self.root, capture_output=True, text=True, timeout=120)
        return p.returncode, p.stdout + p.stderr

    def flags_of(self, command):
        if command not in self.help:
            self.help[command] = set(re.findall(r"(--[a-z][a-z-]*)", self.run([self.ngdf, command, "--help"])[1]))
        return self.help[command] | self.common

    def problem(self, where, text):
        self.problems.append(f"{where}: {text}")

    def check(self, where, command):
        try:
            words = shlex.split(command, comments=True)
        except ValueError:
            words = command.split()
        for w in words:
            for path in re.findall(r"((?:recipes|scripts)/[A-Za-z0-9_./-]+)", w):
                path = path.rstrip(".,;:)")
                if any(c in path for c in "<{*") or path.endswith("/"):
                    continue
                if not os.path.exists(os.path.join(self.root, path)):
                    self.problem(where, f"'{path}' does not exist (in: {command})")
        # The ngdf invocation inside the command, if any.
        at = next((i for i, w in enumerate(words) if w == "ngdf" or (w.endswith("/apps/ngdf") and "=" not in w)), None)
        if at is None or at + 1 >= len(words):
            return
        sub, args = words[at + 1], words[at + 2:]
        if sub.startswith("-") and sub != "--version":
            return
        if sub not in self.commands:
            self.problem(where, f"'ngdf {sub}' is not a command of `ngdf --help` (in: {command})")
            return
        known = self.flags_of(sub)
        for a in args:
            flag = a.split("=")[0]
            if flag.startswith("--") and flag not in known:
                self.problem(where, f"'ngdf {sub}' has no option {flag} (in: {command})")
        if sub in ("run", "status") and args and args[0].startswith("recipes/") and not is_placeholder(args[0]):
            argv = [self.ngdf, "status", args[0], "--workdir", os.path.join(self.scratch, "w")]
            i = 1
            while i < len(args):
                if args[i] == "--set" and i + 1 < len(args):
                    if not is_placeholder(args[i + 1].split("=")[-1]):
                        argv += ["--set", args[i + 1]]
                    i += 2
                else:
                    i += 1
            rc, out = self.run(argv)
            if rc not in (0, 3):
                self.problem(where, f"`{' '.join(argv[1:])}` exits {rc}: {out.strip().splitlines()[-1:]}")


def main():
    root, ngdf = sys.argv[1], os.path.abspath(sys.argv[2])
    checker = Checker(root, ngdf)
    count = 0
    for doc in DOCS:
        for line, text in spans(os.path.join(root, doc)):
            if not re.search(r"(^|[\s/])ngdf\s|scripts/|recipes/", text):
                continue
            for command in expand(text):
                count += 1
                checker.check(f"{doc}:{line}", command)
    shutil.rmtree(checker.scratch, ignore_errors=True)
    for p in checker.problems:
        print(p)
    print(f"doc_commands: {count} commands checked in {', '.join(DOCS)}; {len(checker.problems)} problem(s)")
    return 1 if checker.problems or count < 20 else 0


if __name__ == "__main__":
    sys.exit(main())
