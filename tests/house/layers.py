"""The house's rules, checked on the source tree:

1. Every project include points to the folder itself or to a folder below it (LAYERS).
2. No header under stages/ is included outside stages/ except by the stage registry's users
   (apps/main.cc's command table and apps/ commands that look stages up by name through
   stages/register.h); tests may include stage headers.
3. Every file is at most MAX_LINES lines (LONG_FILES lists the known exceptions, each a debt).

Prints each violation as FILE:LINE: message and exits non-zero when there is one.
    python3 tests/house/layers.py REPO_ROOT
"""
import os
import re
import sys

# What each folder may include besides itself, lowest floor first. The CMake libraries link the
# same way (each folder's CMakeLists.txt).
LAYERS = {
    "core": set(),
    "geometry": {"core"},
    "io": {"core", "geometry"},
    "distributed": {"core"},
    "models": {"core"},
    "robot": {"core"},
    "physics": {"core", "geometry", "robot"},
    "field": {"core", "geometry", "io", "models"},
    "trainer": {"core", "geometry", "io", "distributed", "models", "field"},
    "planner": {"core", "geometry", "io", "models", "field", "robot"},
    "perception": {"core", "geometry", "io"},
    "viz": {"core", "geometry", "io"},
    "rendering": {"core", "geometry", "io"},
    "pipeline": {"core"},
}
BELOW_STAGES = set(LAYERS)
LAYERS["stages"] = BELOW_STAGES
LAYERS["python"] = BELOW_STAGES
LAYERS["bench"] = BELOW_STAGES
LAYERS["apps"] = BELOW_STAGES | {"stages"}
LAYERS["tests"] = BELOW_STAGES | {"stages", "apps", "tests"}

STAGE_HEADER_USERS = {"apps/main.cc"}
REGISTRY = "stages/register.h"
MAX_LINES = 600
# Longer today (2026-12-25), each to be split: the HDF5 helpers (618 lines; their untrusted-file
# probe is io/hdf5_probe.cc), the runner's tests (636, their fake stages shared by two suites) and
# the CLI tests (843, whose wording checks are to become checks of files and exit codes).
LONG_FILES = set()

INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"')


def main(root):
    problems = []
    for folder, allowed in LAYERS.items():
        for directory, _, files in os.walk(os.path.join(root, folder)):
            for name in sorted(files):
                if not name.endswith((".h", ".cc")):
                    continue
                path = os.path.join(directory, name)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as f:
                    lines = f.readlines()
                if len(lines) > MAX_LINES and rel not in LONG_FILES:
                    problems.append(f"{rel}:1: {len(lines)} lines (at most {MAX_LINES})")
                if len(lines) <= MAX_LINES and rel in LONG_FILES:
                    problems.append(f"{rel}:1: {len(lines)} lines: no longer a debt, take it off LONG_FILES")
                for number, line in enumerate(lines, 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    target = m.group(1)
                    if target not in LAYERS and target != folder:
                        continue  # a system or third-party header
                    header = line.split('"')[1]
                    if target != folder and target not in allowed:
                        problems.append(f"{rel}:{number}: {folder}/ includes {target}/ (allowed: "
                                        f"{', '.join(sorted(allowed)) or 'nothing else'})")
                    elif (target == "stages" and folder not in ("stages", "tests") and header != REGISTRY
                            and rel not in STAGE_HEADER_USERS):
                        problems.append(f"{rel}:{number}: includes the stage header {header} (a stage is used "
                                        "through the registry; what it shares belongs in a library below)")
    for p in problems:
        print(p)
    print(f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")))
