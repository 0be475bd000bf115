#!/usr/bin/python3
"""Checks the include directions of docs/architecture.md: every C++ file under a folder of its
layout table may include only the folders that table's row lists, and only the rows marked
"[torch]" may include libtorch. The table is the single statement of the rules; this script only
reads it.

  scripts/check_includes.py [SOURCE_DIR]   # exit 0 when every #include is allowed, else 1

A rule row looks like
  | `src/data/` | what it owns | `core` `io` `motion` `text` |
  | `src/model/` [torch] | what it owns | `core` `io` |
The third cell lists the folders (`core` is src/core/, `stmc` the public headers in
include/stmc/) that files in the row's folder may include besides their own; `*` allows all.
"""
import os
import re
import sys

ROW = re.compile(r"^\|\s*`([^`]+/)`\s*(\[torch\])?\s*\|(.*)\|(.*)\|\s*$")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SOURCES = (".cpp", ".h", ".hpp", ".inc")


def read_rules(doc):
    rules = {}  # folder -> (allowed set or None for any, torch allowed)
    for line in open(doc, encoding="utf-8"):
        m = ROW.match(line.strip())
        if not m:
            continue
        folder, torch, allowed = m.group(1), m.group(2) is not None, m.group(4)
        names = re.findall(r"`([^`]+)`", allowed)
        rules[folder] = (None if "*" in names else set(names), torch)
    return rules


def project_folder(include):
    """The folder an include names: "data/x.h" -> "data", "stmc/engine.h" -> "stmc"."""
    return include.split("/", 1)[0] if "/" in include else None


def check(root):
    root = os.path.abspath(root)
    doc = os.path.join(root, "docs", "architecture.md")
    rules = read_rules(doc)
    if not rules:
        print(f"check_includes: no rule rows in {doc}", file=sys.stderr)
        return 1
    src_folders = {f.split("/")[1] for f in rules if f.startswith("src/")}
    known = src_folders | {"stmc"}
    problems, checked = [], 0
    for folder, (allowed, torch) in sorted(rules.items()):
        base = os.path.join(root, folder)
        if not os.path.isdir(base):
            problems.append(f"{doc}: the table lists {folder}, which does not exist")
            continue
        own = folder.rstrip("/").split("/")[-1]
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = [d for d in dirnames if d != "node_modules"]
            # A sub-folder with a row of its own is checked by that row.
            dirnames[:] = [d for d in dirnames
                           if os.path.relpath(os.path.join(dirpath, d), root) + "/" not in rules]
            for name in sorted(filenames):
                if not name.endswith(SOURCES):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                checked += 1
                for n, line in enumerate(open(path, encoding="utf-8", errors="replace"), 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    quote, inc = m.group(1), m.group(2)
                    if quote == "<" and (inc.startswith("torch/") or inc.startswith("ATen/")):
                        if not torch:
                            problems.append(f"{rel}:{n}: includes <{inc}>, but {folder} is not a "
                                            "libtorch folder ([torch] in docs/architecture.md)")
                        continue
                    if quote != '"':
                        continue
                    target = project_folder(inc)
                    if target not in known or target == own or allowed is None:
                        continue  # a file of its own folder, or not a project folder
                    if target not in allowed:
                        where = "include/stmc/" if target == "stmc" else f"src/{target}/"
                        problems.append(f"{rel}:{n}: includes \"{inc}\", but {folder} may not "
                                        f"include {where} (docs/architecture.md)")
    if len(src_folders) != len([d for d in os.listdir(os.path.join(root, "src"))
                                if os.path.isdir(os.path.join(root, "src", d))]):
        missing = sorted(d for d in os.listdir(os.path.join(root, "src"))
                         if os.path.isdir(os.path.join(root, "src", d)) and d not in src_folders)
        for d in missing:
            problems.append(f"{doc}: src/{d}/ has no row in the layout table")
    for p in problems:
        print(p, file=sys.stderr)
    sys.stderr.flush()
    print(f"check_includes: {checked} files in {len(rules)} folders, "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(check(sys.argv[1] if len(sys.argv) > 1 else
                   os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")))
