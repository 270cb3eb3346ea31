#!/usr/bin/env python3
"""The shipped recipes: each one resolves, none types a path into another recipe's workdir, and
recipes/README.md's table names every one of them.

Usage: recipes_check.py SOURCE_DIR NGDF_BINARY

  - every recipe that is not a base (base.yaml, *_base.yaml: partial settings merged under others)
    resolves through `ngdf status RECIPE --workdir-root SCRATCH` (exit 0 or 3; 2 is a bad recipe);
  - outside comments, `work/` appears only on the `workdir:` line: another recipe's workdir is
    named by `upstream: FILE` and `{upstream}/...` paths;
  - every recipe file matches a path or pattern in a code span of recipes/README.md (paths
    relative to recipes/; `{a,b}`, `*` and `<kind>` expand).
Prints each problem and exits 1 if there is any.
"""
import fnmatch
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from doc_commands import expand, spans  # noqa: E402


def main():
    root, ngdf = sys.argv[1], os.path.abspath(sys.argv[2])
    recipes_dir = os.path.join(root, "recipes")
    recipes = sorted(
        os.path.relpath(os.path.join(d, f), recipes_dir)
        for d, _, files in os.walk(recipes_dir) for f in files if f.endswith(".yaml"))
    problems = []
    scratch = tempfile.mkdtemp(prefix="ngdf_recipes_check_")
    patterns = []
    for _, text in spans(os.path.join(recipes_dir, "README.md")):
        for t in expand(text):
            patterns.extend(w for w in t.split() if w.endswith(".yaml"))
    try:
        for recipe in recipes:
            path = os.path.join(recipes_dir, recipe)
            for number, line in enumerate(open(path, encoding="utf-8"), 1):
                code = line.split("#", 1)[0]
                if "work/" in code and not code.lstrip().startswith("workdir:"):
                    problems.append(f"recipes/{recipe}:{number}: a path into a workdir; name its recipe with "
                                    f"`upstream:` and write {{upstream}}/...: {code.strip()}")
            if not any(fnmatch.fnmatch(recipe, p) for p in patterns):
                problems.append(f"recipes/{recipe}: not named in recipes/README.md's table")
            if os.path.basename(recipe) == "base.yaml" or recipe.endswith("_base.yaml"):
                continue
            p = subprocess.run([ngdf, "status", path, "--workdir-root", scratch], cwd=root,
                               capture_output=True, text=True, timeout=120)
            if p.returncode not in (0, 3):
                problems.append(f"recipes/{recipe}: `ngdf status` exits {p.returncode}: "
                                f"{(p.stdout + p.stderr).strip().splitlines()[-1:]}")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    for p in problems:
        print(p)
    print(f"recipes_check: {len(recipes)} recipes checked; {len(problems)} problem(s)")
    return 1 if problems or len(recipes) < 10 else 0


if __name__ == "__main__":
    sys.exit(main())
