#!/usr/bin/env python3
"""Every citation of docs/model.md in the repository names a section or open question that
exists there, and nothing cites the team's notes outside the repository (a user who clones it
does not have them). Usage: test_citations.py REPO_ROOT"""
import os
import re
import sys
from pathlib import Path

root = Path(sys.argv[1])
model = (root / "docs" / "model.md").read_text()
sections = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", model, re.M))
questions = set(re.findall(r"\*\*(Q\d+) ", model))
assert {"2", "3", "6.1", "12", "14.1"} <= sections, sections  # the reader works
assert {"Q1", "Q9", "Q17"} <= questions, questions

files = []  # the source tree, without build folders (no git needed: the fresh root may have none)
for folder, dirs, names in os.walk(root):
    dirs[:] = [d for d in dirs if not (d.startswith("build") or d.startswith(".") or d == "node_modules")]
    files += [os.path.relpath(os.path.join(folder, n), root) for n in names]
REF = r"(?:\d+(?:\.\d+)?(?:-\d+)?|Q\d+)"
cite = re.compile(r"docs/model\.md(?:'s)?(?:\s+sections?)?\s+(" + REF + r"(?:(?:,\s*|\s+)" + REF + r")*)")
bad, outside, count = [], [], 0
for name in files:
    path = root / name
    if name == "docs/model.md" or path.suffix not in {".cpp", ".hpp", ".md", ".json", ".py", ".sh", ".txt"}:
        continue
    text = path.read_text(errors="replace")
    for line_no, line in enumerate(text.splitlines(), 1):
        if "shared/reference" in line and name != "tests/docs/test_citations.py":
            outside.append(f"{name}:{line_no}: {line.strip()}")
        for m in cite.finditer(line):
            for ref in re.findall(r"Q\d+|\d+(?:\.\d+)?(?:-\d+)?", m.group(1)):
                count += 1
                if ref.startswith("Q"):
                    ok = ref in questions
                elif "-" in ref:  # a range of whole sections
                    a, b = ref.split("-")
                    ok = all(str(k) in sections for k in range(int(a), int(b) + 1))
                else:
                    ok = ref in sections
                if not ok:
                    bad.append(f"{name}:{line_no}: docs/model.md {ref}")
assert count > 20, f"only {count} citations found: the pattern no longer matches the code's style"
assert not outside, "cites notes outside the repository:\n" + "\n".join(outside)
assert not bad, "cites what docs/model.md does not have:\n" + "\n".join(bad)
print(f"test_citations: {count} citations of docs/model.md, all to sections {len(sections)} / questions {len(questions)} that exist")
