#!/usr/bin/env python3
"""docs/model.md's map from stages and equations to functions names only
functions and files that exist: each `name` in the map's table, and in the
paragraph after it, must be declared in a core/ header, each `core/...` path
must be a file. Usage: check_model_map.py SOURCE_DIR"""
import glob
import os
import re
import sys

src = sys.argv[1]
text = open(os.path.join(src, "docs", "model.md"), encoding="utf-8").read()
start = text.index("**The step and where each equation lives.**")
end = text.index("\n## ", start)
block = text[start:end]
headers = "".join(open(p, encoding="utf-8").read() for p in glob.glob(os.path.join(src, "core", "*.hpp")))
sources = headers + "".join(open(p, encoding="utf-8").read() for p in glob.glob(os.path.join(src, "core", "*.cpp")))
problems = []
names = re.findall(r"`([^`]+)`", block)
if len(names) < 30:
    problems.append("the map names only %d things; was it cut?" % len(names))
for name in names:
    name = name.rstrip("()")
    if "/" in name:
        if not os.path.isfile(os.path.join(src, name)):
            problems.append("%s: no such file" % name)
        continue
    parts = name.split("::")
    last = parts[-1]
    # A function, class or struct of that name declared in a header (a stage
    # may be defined in step.cpp and declared in step.hpp).
    if not re.search(r"\b(class|struct)\s+%s\b|\b%s\s*\(" % (re.escape(last), re.escape(last)), headers):
        problems.append("%s: not declared in any core/ header" % name)
    for scope in parts[:-1]:
        if scope != "stages" and not re.search(r"\b(class|struct)\s+%s\b" % re.escape(scope), sources):
            problems.append("%s: no class %s in core/" % (name, scope))
for p in problems:
    print("docs/model.md:", p)
print("checked %d names in the map" % len(names))
sys.exit(1 if problems else 0)
