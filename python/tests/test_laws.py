"""Navigation laws written in Python, run by formation_sim (embedded
interpreter) and by the Python package (the host's interpreter): one module
copy per robot, params checked by the scenario loader, and a law that
raises, returns a wrong type or a NaN ends the run cleanly; the same for
tracking controllers (compute) in an integrated run.

Run: PYTHONPATH=build/python /usr/bin/python3 python/tests/test_laws.py
(environment: FORMATION_SIM, the formation_sim of the same build)."""

import csv
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import textwrap
import unittest

import numpy as np

import formation

LAWS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "laws")
SIM = os.environ.get("FORMATION_SIM", os.path.join(formation._paths.BUILD_DIR, "sim", "formation_sim"))


def scenario_text(law, params="{}", duration_s=3.0):
    # Fig. 2's four robots (scenarios/fig2_n4_alpha1.yaml) with another law.
    return textwrap.dedent(f"""\
        name: python_law_test
        kind: navigation
        duration_s: {duration_s}
        sample_time_s: 0.01
        substeps: 5
        navigation:
          law: {law}
          params: {params}
        centre:
          position_m: [0.0, 0.0]
          law: {{kind: none}}
        robots:
          - {{id: 1, position_m: [0.0, 2.0]}}
          - {{id: 2, position_m: [1.0, 2.0]}}
          - {{id: 3, position_m: [2.0, 0.0]}}
          - {{id: 4, position_m: [0.0, 1.0]}}
        """)


class LawTestBase(unittest.TestCase):
    """Work directory and helpers of the tests below."""

    ROWS_BEFORE_FAILURE = 51  # samples recorded when sample 50 fails

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="formation_law_test_")
        # The laws live outside the repository, beside the scenario.
        for f in ("ring_law.py", "faulty_law.py"):
            shutil.copy(os.path.join(LAWS, f), os.path.join(self.tmp, f))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def write(self, name, text):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def sim(self, scenario, out):
        # --force: several runs of a test write the same "out".
        return subprocess.run([SIM, scenario, "--out", out, "--no-plots", "-q", "--force"], text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)

    def status(self, out):
        with open(os.path.join(out, "status.json")) as f:
            return json.load(f)

    def rows(self, out):
        with open(os.path.join(out, "trajectory.csv")) as f:
            return list(csv.reader(f))[1:]

    def check_failed_cleanly(self, cls, p, out, expect):
        self.assertEqual(p.returncode, 1, p.stderr)
        st = self.status(out)
        self.assertEqual(st["status"], "failed")
        for text in expect:
            self.assertIn(text, st["reason"])
            self.assertIn(text, p.stderr)  # formation_sim's log
        # Nothing recorded is lost: samples 0..50 of all four robots (the
        # law fails computing sample 51; a controller's torques of sample 50
        # are in row 50: 0..49), equal to the run that never fails.
        rows = self.rows(out)
        self.assertEqual(len(rows), self.ROWS_BEFORE_FAILURE * 4)
        self.assertEqual(rows, self.reference_rows(cls)[:self.ROWS_BEFORE_FAILURE * 4])

    def reference_rows(self, cls):
        # The same law never failing (fail_step beyond the run).
        _, out, p = self.failing_run(cls, fail_step=10**6)
        self.assertEqual(p.returncode, 0, p.stderr)
        return self.rows(out)


class LawTest(LawTestBase):
    # -- one module per robot -------------------------------------------------

    def test_module_copy_per_robot_sim_and_package(self):
        sc = self.write("ring.yaml", scenario_text("python:ring_law.py:RingLaw", "{radius_m: 1.2}",
                                                   duration_s=40.0))
        out = os.path.join(self.tmp, "sim")
        p = self.sim(sc, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(self.status(out)["status"], "complete")
        # The package runs the same law in its own interpreter: same bytes.
        run = formation.run(sc, os.path.join(self.tmp, "py"))
        with open(os.path.join(out, "trajectory.csv"), "rb") as a, \
                open(os.path.join(run.directory, "trajectory.csv"), "rb") as b:
            self.assertEqual(a.read(), b.read())
        # The law did what it says: the four agents approach the square
        # whose radius r balances the pull and the repulsion of the three
        # others (two at r sqrt 2, one at 2 r): k (r - R) = (sqrt(2)/2 + 1/4) / r^2,
        # with k = 4 N/m, R = 1.2 m, a unit repulsion gain.
        k, ring, push = 4.0, 1.2, math.sqrt(2) / 2 + 0.25
        r = ring
        for _ in range(100):  # fixed point of r = R + push / (k r^2)
            r = ring + push / (k * r * r)
        end = run.agent_p[-1] - run.centre[-1]
        radii = np.hypot(end[:, 0], end[:, 1])
        np.testing.assert_allclose(radii, r, atol=0.01)

    def test_a_shared_module_is_detected(self):
        # The law's own check works: two law objects on one module copy (what
        # formation_sim must not do) make it raise. Built here by hand.
        import importlib.util
        spec = importlib.util.spec_from_file_location("ring_shared", os.path.join(self.tmp, "ring_law.py"))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)

        class Setup:
            params = {"radius_m": 1.0, "gain_Npm": 1.0, "repulsion_Nm2": 1.0}

            def __init__(self, i):
                self.self_id = i

        class Inp:
            team = ()

        class State:
            p = (1.0, 0.0)
            v = (0.0, 0.0)

        a, b = mod.RingLaw(Setup(1)), mod.RingLaw(Setup(2))
        a.force(Inp(), State(), State())
        with self.assertRaisesRegex(RuntimeError, "the module is shared"):
            b.force(Inp(), State(), State())

    # -- params and names -----------------------------------------------------

    def test_unknown_param_refused_with_position(self):
        sc = self.write("bad.yaml", scenario_text("python:ring_law.py:RingLaw", "{radius_m: 1.2, bogus: 3}"))
        p = self.sim(sc, os.path.join(self.tmp, "out"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertRegex(p.stderr, re.escape(sc) + r":\d+:\d+: navigation\.params\.bogus: ")
        with self.assertRaises(formation.ScenarioError):
            formation.load_scenario(sc)

    def test_wrong_param_type_refused(self):
        sc = self.write("bad.yaml", scenario_text("python:ring_law.py:RingLaw", "{radius_m: wide}"))
        p = self.sim(sc, os.path.join(self.tmp, "out"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertRegex(p.stderr, r":\d+:\d+: navigation\.params\.radius_m: ")

    def test_bad_names_refused(self):
        for law, problem in (("python:no_such_file.py:RingLaw", "no such file"),
                             ("python:ring_law.py:NoSuchClass", "defines no 'NoSuchClass'"),
                             ("python:ring_law.py", "expected python:path/to/file.py:ClassName")):
            sc = self.write("bad.yaml", scenario_text(law))
            p = self.sim(sc, os.path.join(self.tmp, "out"))
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertRegex(p.stderr, r":\d+:\d+: navigation\.law: ")
            self.assertIn(problem, p.stderr)

    def test_law_file_that_raises_on_import(self):
        self.write("broken.py", "import no_such_module_anywhere\n")
        sc = self.write("bad.yaml", scenario_text("python:broken.py:Law"))
        p = self.sim(sc, os.path.join(self.tmp, "out"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("ModuleNotFoundError", p.stderr)
        self.assertIn("Traceback (most recent call last)", p.stderr)

    # -- failures during the run ---------------------------------------------

    def failing_run(self, cls, fail_step=50):
        sc = self.write(f"{cls}_{fail_step}.yaml", scenario_text(f"python:faulty_law.py:{cls}",
                                                     f"{{fail_robot: 2, fail_step: {fail_step}}}"))
        out = os.path.join(self.tmp, f"{cls}_{fail_step}")
        p = self.sim(sc, out)
        return sc, out, p

    def test_exception_fails_the_run_with_traceback_and_robot(self):
        sc, out, p = self.failing_run("RaisingLaw")
        self.check_failed_cleanly("RaisingLaw", p, out, [
            "robot 2: navigation law python:", "faulty_law.py:RaisingLaw", "at sample 50",
            "Traceback (most recent call last)", "in helper_that_fails",
            "ZeroDivisionError: the law of robot 2 divides by zero at step 50"])
        # The package raises RunFailed with the same reason and the rows.
        with self.assertRaises(formation.RunFailed) as cm:
            formation.run(sc)
        self.assertIn("ZeroDivisionError", cm.exception.reason)
        self.assertEqual(len(cm.exception.run.table), 51 * 4)

    def test_wrong_return_type_fails_the_run(self):
        _, out, p = self.failing_run("WrongTypeLaw")
        self.check_failed_cleanly("WrongTypeLaw", p, out, [
            "robot 2: navigation law python:", "returned 'not a force' (str), not a force"])

    def test_nan_is_caught_by_the_divergence_check(self):
        _, out, p = self.failing_run("NanLaw")
        self.check_failed_cleanly("NanLaw", p, out, ["the run diverged: robot 2, step 51"])


def controller_scenario_text(controller, params="{}"):
    # tests/integration/scenarios/integrated_backstepping_short.yaml with
    # another controller, cut to a 1 s hold and 3 s.
    return textwrap.dedent(f"""\
        name: python_controller_test
        kind: integrated
        duration_s: 3.0
        sample_time_s: 0.01
        substeps: 5
        formation: {{alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}}
        agent: {{max_speed_mps: 1.5}}
        centre:
          position_m: [4.0, 5.0]
          law: {{kind: constant, force_N: [3.0, 3.0]}}
        robots:
          - {{id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}}
          - {{id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}}
          - {{id: 3, position_m: [4.0, 4.0], heading_rad: 0.0}}
          - {{id: 4, position_m: [5.0, 1.0], heading_rad: 0.0}}
        schedule: {{hold_s: 1.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1,
                    join: continuous, curve: quintic}}
        tracking:
          controller: {controller}
          params: {params}
        """)


class ControllerTest(LawTestBase):
    """Tracking controllers in Python: the same checks and failure path."""

    ROWS_BEFORE_FAILURE = 50  # the torques of sample 50 are row 50's

    def setUp(self):
        super().setUp()
        shutil.copy(os.path.join(LAWS, "faulty_controller.py"), os.path.join(self.tmp, "faulty_controller.py"))

    def test_unknown_param_refused_with_position(self):
        sc = self.write("bad.yaml", controller_scenario_text("python:faulty_controller.py:NanController",
                                                             "{fail_step: 5, bogus: 3}"))
        p = self.sim(sc, os.path.join(self.tmp, "out"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertRegex(p.stderr, re.escape(sc) + r":\d+:\d+: tracking\.params\.bogus: ")

    def test_class_without_compute_refused(self):
        # A navigation law's class is not a controller.
        sc = self.write("bad.yaml", controller_scenario_text("python:faulty_law.py:RaisingLaw"))
        p = self.sim(sc, os.path.join(self.tmp, "out"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertRegex(p.stderr, r":\d+:\d+: tracking\.controller: ")
        self.assertIn("has no method compute(self, inp)", p.stderr)

    def failing_run(self, cls, fail_step=50):
        sc = self.write(f"{cls}_{fail_step}.yaml", controller_scenario_text(
            f"python:faulty_controller.py:{cls}", f"{{fail_robot: 2, fail_step: {fail_step}}}"))
        out = os.path.join(self.tmp, f"{cls}_{fail_step}")
        return sc, out, self.sim(sc, out)

    def test_controller_exception_fails_the_run(self):
        sc, out, p = self.failing_run("RaisingController")
        self.check_failed_cleanly("RaisingController", p, out, [
            "robot 2: tracking controller python:", "faulty_controller.py:RaisingController",
            "compute() at sample 50", "Traceback (most recent call last)", "in helper_that_fails",
            "ZeroDivisionError: the controller of robot 2 divides by zero at step 50"])
        # The package (its own interpreter) fails the same way.
        with self.assertRaises(formation.RunFailed) as cm:
            formation.run(sc)
        self.assertIn("ZeroDivisionError", cm.exception.reason)
        self.assertEqual(len(cm.exception.run.table), 50 * 4)

    def test_controller_wrong_return_type_fails_the_run(self):
        _, out, p = self.failing_run("WrongTypeController")
        self.check_failed_cleanly("WrongTypeController", p, out, [
            "robot 2: tracking controller python:",
            "returned {'tau_L': 0.0} (dict), not torques: expected two numbers (tau_L, tau_R)"])

    def test_controller_nan_is_caught_by_the_divergence_check(self):
        _, out, p = self.failing_run("NanController")
        self.check_failed_cleanly("NanController", p, out, ["the run diverged: robot 2, step 50 (t = 0.5 s): tau_right_Nm = nan"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
