#!/usr/bin/env python3
"""The hostile-input battery (test/hostile/hostile_inputs.py) against the nodelet in a manager.

Each input is given as map_model to a nodelet of its own, loaded into the one manager that also
runs a healthy map_builder nodelet. For each: set_grid answers (an error naming the model file for a
refused one, maps for a loaded one) with no line longer than a few hundred bytes per value; the
nodelet unloads; the manager is the same process; the healthy nodelet still builds its maps; and the
manager's peak memory stays far below the load worker's limit (the parsers never ran in it).
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import roslib.packages
import rospkg
import rospy
import rostest

from hostile_common import node_pid, status_kib, stop
from map_builder.srv import SetGrid

sys.path.insert(0, os.path.join(rospkg.RosPack().get_path("map_builder"), "test", "hostile"))
import hostile_inputs  # noqa: E402

GRID = (-0.463, -0.463, 0.037, 0.1, 30, 20, 10, 2)
MEMORY_LIMIT_MB = 1024
TIME_LIMIT_S = 10
MESSAGE_LIMIT = 2000
NODELET = roslib.packages.find_node("nodelet", "nodelet")[0]
MANAGER = "/battery_manager"


class HostileBattery(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("hostile_battery_test")
        cls.tmp = tempfile.mkdtemp(prefix="map_builder_hostile_battery_")
        cls.cases = [c for c in hostile_inputs.make_battery(os.path.join(cls.tmp, "inputs")) if not c.cli_only]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def load_nodelet(self, name, case):
        """`nodelet load` of map_builder in namespace /<name> (its services there, its parameters in
        /<name>/map_builder); unloaded when the returned process gets SIGINT."""
        private = "/%s/map_builder" % name
        rospy.set_param(private + "/map_model", case.model)
        rospy.set_param(private + "/load_cache", False)
        rospy.set_param(private + "/load_memory_limit_mb", MEMORY_LIMIT_MB)
        rospy.set_param(private + "/load_time_limit", float(TIME_LIMIT_S))
        rospy.set_param(private + "/probability_data_file", os.path.join(self.tmp, name) + "/")
        for key, value in case.params.items():
            rospy.set_param(private + "/" + key, value)
        log = open(os.path.join(self.tmp, name + ".log"), "wb")
        return subprocess.Popen([NODELET, "load", "map_builder/MapBuilderNodelet", MANAGER, "__name:=map_builder",
                                 "__ns:=/" + name], stdout=log, stderr=subprocess.STDOUT)

    def test_every_input_is_answered_and_the_manager_lives_on(self):
        rospy.wait_for_service("/healthy/set_grid", 60)
        healthy = rospy.ServiceProxy("/healthy/set_grid", SetGrid)
        self.assertTrue(healthy(*GRID).success)
        manager = node_pid(MANAGER)
        self.assertGreaterEqual(len(self.cases), 60)
        problems = []
        for index, case in enumerate(self.cases):
            name = "hostile_%d" % index
            start = time.monotonic()
            loader = self.load_nodelet(name, case)
            try:
                rospy.wait_for_service("/%s/set_grid" % name, 60)
                response = rospy.ServiceProxy("/%s/set_grid" % name, SetGrid)(*GRID)
            except (rospy.ROSException, rospy.ServiceException) as error:
                problems.append("%s: set_grid not answered: %s" % (case.name, error))
                response = None
            finally:
                loader.send_signal(signal.SIGINT)  # unloads the nodelet
                try:
                    loader.wait(60)
                except subprocess.TimeoutExpired:
                    stop(loader)
            seconds = time.monotonic() - start
            if response is not None:
                problems += self.check(case, response, seconds)
            try:
                if node_pid(MANAGER) != manager:
                    problems.append("%s: the manager is another process" % case.name)
                    break
                if not healthy(*GRID).success:
                    problems.append("%s: the healthy nodelet no longer builds" % case.name)
            except Exception as error:  # the manager is gone: nothing after this can be checked
                problems.append("%s: the manager does not answer: %s" % (case.name, error))
                break
        rospy.loginfo("%d hostile inputs, manager peak %d MiB", len(self.cases), status_kib(manager, "VmHWM") // 1024)
        self.assertLess(status_kib(manager, "VmHWM") // 1024, MEMORY_LIMIT_MB,
                        "the manager's peak memory: the parsers ran in it")
        self.assertEqual(problems, [], "\n".join(problems))

    @staticmethod
    def check(case, response, seconds):
        problems = []
        basename = os.path.basename(case.model)
        if seconds > TIME_LIMIT_S + 30:
            problems.append("%s: answered after %.0f s" % (case.name, seconds))
        for line in response.message.splitlines():
            if len(line) > MESSAGE_LIMIT:
                problems.append("%s: a message line of %d bytes: %s..." % (case.name, len(line), line[:200]))
        if case.outcome == "loaded" and not response.success:
            problems.append("%s: refused: %s" % (case.name, response.message[:500]))
        if case.outcome == "refused" and response.success:
            problems.append("%s: loaded" % case.name)
        if not response.success:
            if basename not in response.message:
                problems.append("%s: the answer does not name the file: %s" % (case.name, response.message[:500]))
            for word in case.words:
                if word.lower() not in response.message.lower():
                    problems.append("%s: '%s' not in: %s" % (case.name, word, response.message[:500]))
        return problems


if __name__ == "__main__":
    rostest.rosrun("map_builder", "hostile_battery", HostileBattery)
