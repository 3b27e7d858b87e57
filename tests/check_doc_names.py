#!/usr/bin/env python3
"""A doc page names only code that exists. Usage:
  check_doc_names.py SOURCE_DIR DOC [START_MARKER]
Checks, in DOC (from START_MARKER to the next `## ` heading, or the whole file),
every backticked
  - path with a directory (`core/step.cpp`): the file exists;
  - Scope::name: a class, struct, enum or namespace Scope and a name in it exist;
  - Suite.Name test: a TEST(Suite, Name) exists in tests/; docs.* / lanes.* ctest
    names: added in tests/CMakeLists.txt;
  - CamelCase type or kConstant: declared somewhere in the code;
  - snake_case name followed by `()` or listed in the map table of
    docs/model.md (START_MARKER given): a function declared in a header."""
import glob
import os
import re
import sys

src, doc = sys.argv[1], sys.argv[2]
marker = sys.argv[3] if len(sys.argv) > 3 else None
text = open(os.path.join(src, doc), encoding="utf-8").read()
if marker:
    start = text.index(marker)
    end = text.find("\n## ", start)
    text = text[start:end if end >= 0 else len(text)]


def read(pattern):
    return "".join(open(p, encoding="utf-8").read() for p in sorted(glob.glob(os.path.join(src, pattern))))


headers = read("core/*.hpp") + read("montecarlo/*.hpp") + read("analysis/*.hpp") + read("app/*.hpp")
code = headers + read("core/*.cpp") + read("montecarlo/*.cpp") + read("analysis/*.cpp") + read("app/*.cpp")
tests = read("tests/*.cpp")
cmake_tests = open(os.path.join(src, "tests", "CMakeLists.txt"), encoding="utf-8").read()

problems = []
names = re.findall(r"`([^`\n]+)`", text)
for raw in names:
    name = raw[:-2] if raw.endswith("()") else raw
    if re.fullmatch(r"[\w.-]+(/[\w.-]+)+", name):
        if not os.path.exists(os.path.join(src, name)):
            problems.append("%s: no such file" % name)
    elif re.fullmatch(r"\w+(::\w+)+", name):
        parts = name.split("::")
        for scope in parts[:-1]:
            if not re.search(r"\b(class|struct|enum class|enum|namespace)\s+(\w+::)*%s\b" % scope, code):
                problems.append("%s: no class, enum or namespace %s" % (name, scope))
        if not re.search(r"\b%s\b" % re.escape(parts[-1]), code):
            problems.append("%s: %s appears nowhere in the code" % (name, parts[-1]))
    elif re.fullmatch(r"(docs|lanes)\.\w+", name):
        if name.split(".", 1)[1] not in cmake_tests:
            problems.append("%s: no such ctest in tests/CMakeLists.txt" % name)
    elif re.fullmatch(r"[A-Z]\w*\.[A-Z]\w*", name):
        suite, test = name.split(".")
        if not re.search(r"TEST(_F|_P)?\(\s*%s\s*,\s*%s\s*\)" % (suite, test), tests):
            problems.append("%s: no such test in tests/" % name)
    elif re.fullmatch(r"(k[A-Z]\w*|[A-Z][a-z]+[A-Z]\w*|[A-Z][a-z]+)", name) and name not in ("NaN",):
        if not re.search(r"\b%s\b" % name, code):
            problems.append("%s: declared nowhere in the code" % name)
    elif re.fullmatch(r"[a-z]\w*", name) and (raw.endswith("()") or marker):
        if "_" in name or raw.endswith("()") or marker:
            if not re.search(r"\b%s\s*\(" % name, headers + code):
                problems.append("%s: no such function" % name)
for p in problems:
    print("%s: %s" % (doc, p))
print("%s: checked %d names" % (doc, len(names)))
sys.exit(1 if problems else 0)
