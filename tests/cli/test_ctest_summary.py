#!/usr/bin/python3
"""ctest of tests/ctest_summary.py on JUnit files and build trees made here.

The summary decides whether CI passes (FORMATION_REQUIRE_ALL=1), so each of
its verdicts is checked on input whose answer is known: the counts of passed,
failed and skipped tests; a skip's reason (a script's last 'SKIP:' line,
GoogleTest's message); a skip that tests/allowed_skips.txt lists passes, one it
does not list fails with --strict only; a label of tests/expected_groups.txt
with no test in the build tree fails with --strict only; unreadable input and
a malformed allowed list are errors, not passes; a test without a label
fails with --strict only.

Usage: test_ctest_summary.py SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

CASES = """<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="t" tests="5">
  <testcase name="unit.a" status="run"><system-out>ok</system-out></testcase>
  <testcase name="unit.b" status="fail"><failure message="Failed"/><system-out>boom</system-out></testcase>
  <testcase name="scale.netns" status="notrun"><skipped message="Test skipped"/>
    <system-out>CHECK: x
SKIP: needs root (CAP_NET_ADMIN) to create network namespaces
</system-out></testcase>
  <testcase name="Isa/T.Avx512" status="notrun"><skipped message="Skipped"/>
    <system-out>[ RUN      ] Isa/T.Avx512
tests/unit/x.cpp:12: Skipped
this CPU has no AVX-512

[  SKIPPED ] Isa/T.Avx512 (0 ms)
</system-out></testcase>
  <testcase name="unit.c" status="run"><system-out>ok</system-out></testcase>
</testsuite>
"""

# A build tree ctest can list: two tests, labels unit and scale.
CTEST_FILE = """add_test(unit.a "true")
set_tests_properties(unit.a PROPERTIES LABELS "unit")
add_test(scale.netns "true")
set_tests_properties(scale.netns PROPERTIES LABELS "scale")
"""


def main():
    src = sys.argv[1]
    script = os.path.join(src, "tests", "ctest_summary.py")
    failures = []

    def expect(cond, what):
        print(("  ok: " if cond else "FAIL: ") + what)
        if not cond:
            failures.append(what)

    with tempfile.TemporaryDirectory() as tmp:
        def path(name, text):
            p = os.path.join(tmp, name)
            with open(p, "w", encoding="utf-8") as f:
                f.write(text)
            return p

        junit = path("junit.xml", CASES)
        build = os.path.join(tmp, "build")
        os.mkdir(build)
        path("build/CTestTestfile.cmake", CTEST_FILE)
        allow_isa = path("allowed_isa.txt", "# comment\n\nIsa/.*Avx512 | the CPU has no AVX-512\n")
        allow_both = path("allowed_both.txt",
                          "Isa/.*Avx512 | the CPU has no AVX-512\nscale\\..* | no root here\n")
        groups = path("groups.txt", "# label dir description\nunit tests unit\nscale tests/scale s\n")
        groups_missing = path("groups_missing.txt", "unit tests unit\nview tests/view live view\n")

        def run(*args):
            r = subprocess.run(["/usr/bin/python3", script, *args], capture_output=True, text=True)
            return r.returncode, r.stdout, r.stderr

        print("CHECK: counts and reasons")
        rc, out, err = run(junit, "--allowed", allow_isa, "--groups", groups, "--build-dir", build)
        expect(rc == 0, f"not strict: exit 0 (got {rc}: {err.strip()})")
        expect("5 tests: 3 ran, 2 passed, 1 failed, 2 skipped" in out, "the counts: " + out.splitlines()[0])
        expect("  FAILED   unit.b" in out, "the failed test is named")
        expect("scale.netns: needs root (CAP_NET_ADMIN) to create network namespaces" in out,
               "a script's reason is its SKIP: line")
        expect("Isa/T.Avx512: this CPU has no AVX-512 (allowed: the CPU has no AVX-512)" in out,
               "GoogleTest's reason, and the allowed list's")
        expect("SKIPPED  scale.netns" in out and "not in tests/allowed_skips.txt" not in out,
               "not strict: an unlisted skip is shown, not failed")

        print("CHECK: --strict")
        rc, out, err = run(junit, "--allowed", allow_isa, "--groups", groups, "--build-dir", build,
                           "--strict")
        expect(rc == 1, f"an unlisted skip fails (exit {rc})")
        expect("scale.netns skipped (needs root" in err and "Isa/T.Avx512" not in err,
               "only the unlisted skip is named: " + err.strip())
        rc, out, err = run(junit, "--allowed", allow_both, "--groups", groups, "--build-dir", build,
                           "--strict")
        expect(rc == 0, f"every skip listed: exit 0 (got {rc}: {err.strip()})")
        rc, out, err = run(junit, "--allowed", allow_both, "--groups", groups_missing,
                           "--build-dir", build, "--strict")
        expect(rc == 1 and "test group 'view' (tests/view) has no test" in err,
               f"a group without a test fails (exit {rc}: {err.strip()})")
        expect("MISSING  test group 'view'" in out and "'unit'" not in err, "only that group is named")
        rc, out, err = run(junit, "--allowed", allow_both, "--groups", groups_missing,
                           "--build-dir", build)
        expect(rc == 0 and "MISSING  test group 'view'" in out,
               "not strict: a missing group is shown, not failed")

        print("CHECK: a test without a label")
        bare = os.path.join(tmp, "bare")
        os.mkdir(bare)
        path("bare/CTestTestfile.cmake", CTEST_FILE + 'add_test(sweep_grid "true")\n')
        rc, out, err = run(junit, "--allowed", allow_both, "--groups", groups, "--build-dir", bare,
                           "--strict")
        expect(rc == 1 and "test sweep_grid has no label" in err and "unit.a" not in err,
               f"--strict: the unlabelled test fails the run, named (exit {rc}: {err.strip()})")
        rc, out, err = run(junit, "--allowed", allow_both, "--groups", groups, "--build-dir", bare)
        expect(rc == 0 and "NO LABEL sweep_grid" in out, f"not strict: shown, not failed (exit {rc})")

        print("CHECK: bad input is an error")
        rc, out, err = run(os.path.join(tmp, "none.xml"), "--allowed", allow_isa, "--groups",
                           groups, "--build-dir", build)
        expect(rc == 2 and "cannot read" in err, f"a missing JUnit file: exit {rc}")
        rc, out, err = run(path("bad.xml", "<testsuite><testcase"), "--allowed", allow_isa,
                           "--groups", groups, "--build-dir", build)
        expect(rc == 2, f"a truncated JUnit file: exit {rc}")
        bad_allowed = path("bad_allowed.txt", "Isa/.* the reason without a bar\n")
        rc, out, err = run(junit, "--allowed", bad_allowed, "--groups", groups, "--build-dir", build)
        expect(rc != 0 and "bad_allowed.txt:1: expected 'REGEX | REASON'" in err,
               f"an allowed line without ' | ': exit {rc}: {err.strip()}")
        bad_regex = path("bad_regex.txt", "Isa/( | unbalanced\n")
        rc, out, err = run(junit, "--allowed", bad_regex, "--groups", groups, "--build-dir", build)
        expect(rc != 0 and "bad regular expression" in err, f"a bad pattern: exit {rc}")

    if failures:
        print(f"FAIL: {len(failures)} check(s) of ctest_summary.py failed", file=sys.stderr)
        return 1
    print("ctest_summary.py test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
