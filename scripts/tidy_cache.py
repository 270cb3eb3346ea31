#!/usr/bin/python3
"""Which sources clang-tidy must look at again, and remembering the ones it passed.

A file's key hashes what its tidy result depends on: clang-tidy's version, .clang-tidy, the
file's compile command (the checkout's path taken out), and the bytes of the file and of every
header its object was built from (ninja's dependency log; system headers by path, size and
modification time). A file whose key is in the cache passed with exactly these inputs before.

  tidy_cache.py pending ROOT BUILD_DIR REGEX    print a regex matching exactly the sources to
                                                check (nothing when none is)
  tidy_cache.py passed ROOT BUILD_DIR REGEX     record every matching source as passed
Cache: $NGDF_TIDY_CACHE_DIR, else ~/.cache/ngdf-tidy (one empty file per key).
"""
import hashlib
import json
import os
import re
import subprocess
import sys


def dependency_log(build_dir):
    """object -> the files it was built from, from ninja's log."""
    text = subprocess.run(["ninja", "-C", build_dir, "-t", "deps"], capture_output=True, text=True).stdout
    deps, current = {}, None
    for line in text.splitlines():
        if line and not line[0].isspace():
            current = deps.setdefault(line.split(": #deps")[0], [])
        elif line.strip() and current is not None:
            current.append(line.strip())
    return deps


def file_part(path, root):
    path = os.path.normpath(path)
    if path.startswith(root + os.sep):
        with open(path, "rb") as f:
            return os.path.relpath(path, root).encode() + b"\0" + hashlib.sha256(f.read()).digest()
    st = os.stat(path)
    return ("%s %d %d" % (path, st.st_size, int(st.st_mtime))).encode()


def keys(root, build_dir, regex):
    version = subprocess.run(["clang-tidy", "--version"], capture_output=True, text=True).stdout
    with open(os.path.join(root, ".clang-tidy"), "rb") as f:
        config = f.read()
    with open(os.path.join(build_dir, "compile_commands.json")) as f:
        entries = json.load(f)
    pattern = re.compile(regex)
    deps = dependency_log(build_dir)
    result = {}
    for entry in entries:
        source = os.path.normpath(os.path.join(entry["directory"], entry["file"]))
        if not pattern.search(source):
            continue
        command = entry.get("command") or " ".join(entry.get("arguments", []))
        output = entry.get("output")
        if not output:
            words = command.split()
            output = words[words.index("-o") + 1] if "-o" in words[:-1] else None
        if not output or output not in deps:  # nothing to key on: always checked
            result[source] = None
            continue
        digest = hashlib.sha256(version.encode() + config)
        digest.update(command.replace(root, "<root>").encode())
        digest.update(file_part(source, root))
        for header in sorted(deps[output]):
            header = os.path.join(build_dir, header) if not os.path.isabs(header) else header
            if os.path.exists(header):
                digest.update(file_part(header, root))
        result[source] = digest.hexdigest()
    return result


def main():
    what, root, build_dir, regex = sys.argv[1:5]
    # As compile_commands.json spells them (no symlinks resolved), so the regex matches its paths.
    root, build_dir = os.path.abspath(root), os.path.abspath(build_dir)
    cache = os.environ.get("NGDF_TIDY_CACHE_DIR") or os.path.expanduser("~/.cache/ngdf-tidy")
    os.makedirs(cache, exist_ok=True)
    pending = []
    for source, key in sorted(keys(root, build_dir, regex).items()):
        marker = os.path.join(cache, key) if key else None
        if what == "pending" and not (marker and os.path.exists(marker)):
            pending.append(source)
        elif what == "passed" and marker:
            open(marker, "w").close()
    if pending:
        print("^(" + "|".join(re.escape(p) for p in pending) + ")$")


if __name__ == "__main__":
    main()
