"""Helpers shared by the contact and camera rostest checks (imported, not a test itself)."""
import pathlib
import subprocess
import sys
import threading

import rospy

WAIT_S = 10.0
REPO = pathlib.Path(__file__).resolve().parents[2]


class Recorder:
    """Every message of one topic with its ROS receive time."""

    def __init__(self, topic, msg_type):
        self.messages = []
        self.cond = threading.Condition()
        self.sub = rospy.Subscriber(topic, msg_type, self.on_msg, queue_size=1000)

    def on_msg(self, msg):
        with self.cond:
            self.messages.append((msg, rospy.Time.now()))
            self.cond.notify_all()

    def wait_for(self, predicate, what, timeout_s=WAIT_S):
        deadline = rospy.Time.now() + rospy.Duration(timeout_s)
        with self.cond:
            while not predicate(self.messages):
                remaining = (deadline - rospy.Time.now()).to_sec()
                if remaining <= 0 or rospy.is_shutdown():
                    raise AssertionError(f"timed out waiting for {what} on {self.sub.name}; "
                                         f"got {len(self.messages)} messages")
                self.cond.wait(min(remaining, 0.1))
            return list(self.messages)


def start_node(script, name, *args, env=None):
    """A surgsync node run by path (rosrun would also search the workspaces inside the repo)."""
    return subprocess.Popen([sys.executable, str(REPO / "nodes" / script), f"__name:={name}", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def finish(proc, timeout_s=30):
    """(exit code, stdout + stderr) of a node expected to exit by itself."""
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"node did not exit within {timeout_s} s: {out}{err}")
    return proc.returncode, out + err


def stop(proc):
    if proc.poll() is None:
        proc.terminate()
    return finish(proc)
