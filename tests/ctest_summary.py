#!/usr/bin/env python3
"""Summary of a ctest run from its JUnit file (ctest --output-junit).

Prints how many tests ran, passed, failed and skipped, and every skipped test
with its reason. With --strict (FORMATION_REQUIRE_ALL=1, as in CI) it also
fails the run when
  - a test skipped that tests/allowed_skips.txt does not list, or
  - a label of tests/expected_groups.txt has no test in the build tree, or
  - a test of the build tree carries no label (docs/testing.md: every test
    carries its group's label).
Exit status: 0 when nothing of the above is wrong (failed tests are ctest's
own exit status, which run_tests.sh keeps), 1 otherwise, 2 on bad input.
"""
import argparse
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET


def read_allowed(path):
    allowed = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            pattern, sep, reason = line.partition(" | ")
            if not sep or not reason.strip():
                sys.exit(f"{path}:{n}: expected 'REGEX | REASON'")
            try:
                allowed.append((re.compile(pattern.strip()), reason.strip()))
            except re.error as e:
                sys.exit(f"{path}:{n}: bad regular expression: {e}")
    return allowed


def read_groups(path):
    groups = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                label, directory = line.split()[:2]
                groups.append((label, directory))
    return groups


def skip_reason(output, message):
    """The reason a test gave for skipping: its last 'SKIP:' line, or the
    message GoogleTest prints after 'Skipped'."""
    lines = output.splitlines()
    for pattern in (r"SKIP: (.+)", r"SKIPPED(?: \(not passed\))?: (.+)"):
        for line in reversed(lines):
            m = re.search(pattern, line)
            if m and not line.startswith("[  SKIPPED ]"):
                return m.group(1).strip()
    for i, line in enumerate(lines):
        if line.rstrip().endswith(": Skipped") and i + 1 < len(lines):
            return lines[i + 1].strip()
    return message or "no reason printed"


def labels_in_build(build_dir):
    """(tests per label, the names of the tests without a label) of a build tree."""
    out = subprocess.run(["ctest", "--show-only=json-v1"], cwd=build_dir, check=True,
                         capture_output=True, text=True).stdout
    counts = {}
    unlabelled = []
    for test in json.loads(out).get("tests", []):
        labels = [label for prop in test.get("properties", []) if prop.get("name") == "LABELS"
                  for label in prop.get("value", [])]
        for label in labels:
            counts[label] = counts.get(label, 0) + 1
        if not labels:
            unlabelled.append(test.get("name", "?"))
    return counts, unlabelled


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("junit", help="ctest's JUnit file")
    ap.add_argument("--allowed", required=True, help="tests/allowed_skips.txt")
    ap.add_argument("--groups", required=True, help="tests/expected_groups.txt")
    ap.add_argument("--build-dir", required=True, help="the ctest build tree")
    ap.add_argument("--strict", action="store_true", help="FORMATION_REQUIRE_ALL=1")
    a = ap.parse_args()

    allowed = read_allowed(a.allowed)
    try:
        root = ET.parse(a.junit).getroot()
    except (OSError, ET.ParseError) as e:
        print(f"ctest summary: cannot read {a.junit}: {e}", file=sys.stderr)
        return 2
    passed, failed, skipped = [], [], []
    for case in root.iter("testcase"):
        name = case.get("name", "?")
        out = "".join(e.text or "" for e in case.iter("system-out"))
        skip = case.find("skipped")
        if skip is not None or case.get("status") in ("notrun", "disabled"):
            message = skip.get("message", "") if skip is not None else case.get("status")
            skipped.append((name, skip_reason(out, message)))
        elif case.find("failure") is not None or case.find("error") is not None or \
                case.get("status") == "fail":
            failed.append(name)
        else:
            passed.append(name)

    problems = []
    ran = len(passed) + len(failed)
    print(f"ctest summary: {ran + len(skipped)} tests: {ran} ran, {len(passed)} passed, "
          f"{len(failed)} failed, {len(skipped)} skipped")
    for name in failed:
        print(f"  FAILED   {name}")
    for name, reason in skipped:
        why = next((r for p, r in allowed if p.fullmatch(name)), None)
        if why is not None:
            print(f"  skipped  {name}: {reason} (allowed: {why})")
        else:
            print(f"  SKIPPED  {name}: {reason}"
                  + (" -- not in tests/allowed_skips.txt" if a.strict else ""))
            if a.strict:
                problems.append(f"{name} skipped ({reason})")

    counts, unlabelled = labels_in_build(a.build_dir)
    for name in unlabelled:
        msg = f"test {name} has no label"
        print(f"  NO LABEL {name}")
        if a.strict:
            problems.append(msg)
    for label, directory in read_groups(a.groups):
        if label != "-" and counts.get(label, 0) == 0:
            msg = f"test group '{label}' ({directory}) has no test in {a.build_dir}"
            print(f"  MISSING  {msg}")
            if a.strict:
                problems.append(msg)

    if problems:
        print("ctest summary: FAILED (FORMATION_REQUIRE_ALL=1): " + "; ".join(problems),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
