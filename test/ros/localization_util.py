"""Synthetic inputs of the localization rostests (a room as an OccupancyGrid, local maps of its walls) and
watches of its outputs (reports, poses, the map -> odom tf, log messages)."""
import math
import threading

import numpy as np
import rospy
from geometry_msgs.msg import Point, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import PointField
from tf2_msgs.msg import TFMessage
from trinocular_nbv.msg import LocalMap, RegistrationReport

from cloud_util import wait_for

RESOLUTION_M = 0.05
# Cell centres fall on multiples of the resolution, so the walls below run through cell centres.
GRID_ORIGIN_M = (-0.5 - RESOLUTION_M / 2, -0.5 - RESOLUTION_M / 2)
GRID_SIZE = (180, 140)  # cells: 9 m x 7 m around the 8 m x 6 m room


def room_segments():
    """The walls of an 8 m x 6 m room and the outline of a 0.6 m x 0.5 m box inside it [m]."""
    corners = [(0, 0), (8, 0), (8, 6), (0, 6)]
    box = [(5.0, 2.0), (5.6, 2.0), (5.6, 2.5), (5.0, 2.5)]
    return [(a, b) for ring in (corners, box) for a, b in zip(ring, ring[1:] + ring[:1])]


def sample_segments(segments, spacing_m):
    points = []
    for (ax, ay), (bx, by) in segments:
        n = max(1, int(round(math.hypot(bx - ax, by - ay) / spacing_m)))
        for i in range(n + 1):
            points.append((ax + (bx - ax) * i / n, ay + (by - ay) * i / n))
    return np.array(points)


def make_grid(segments, frame='map'):
    """An OccupancyGrid: 100 on the segments, 0 inside the room, -1 outside."""
    width, height = GRID_SIZE
    cells = np.full((height, width), -1, dtype=np.int8)
    x = GRID_ORIGIN_M[0] + (np.arange(width) + 0.5) * RESOLUTION_M
    y = GRID_ORIGIN_M[1] + (np.arange(height) + 0.5) * RESOLUTION_M
    inside = (y[:, None] > 0) & (y[:, None] < 6) & (x[None, :] > 0) & (x[None, :] < 8)
    cells[inside] = 0
    for px, py in sample_segments(segments, 0.01):
        cells[int((py - GRID_ORIGIN_M[1]) // RESOLUTION_M), int((px - GRID_ORIGIN_M[0]) // RESOLUTION_M)] = 100
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = RESOLUTION_M
    msg.info.width, msg.info.height = width, height
    msg.info.origin.position.x, msg.info.origin.position.y = GRID_ORIGIN_M
    msg.info.origin.orientation.w = 1.0
    msg.data = cells.ravel().tolist()
    return msg


def occupied_cells(grid):
    return sum(1 for v in grid.data if v == 100)


def compose(a, b):
    """a * b of planar poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def invert(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap(-a[2]))


def wrap(angle):
    return math.atan2(math.sin(angle), math.cos(angle))


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_of(pose):
    """(x, y, yaw) of a geometry_msgs/Pose."""
    return (pose.position.x, pose.position.y, yaw_of(pose.orientation))


def wall_points_local(segments, truth, range_m=5.0, heights=(0.3, 0.8, 1.5)):
    """Points of the segments within range_m of the base pose `truth` in the map, in the base frame, at
    several heights, with floor points (z 0) that the height band drops: an (N, 3) float array."""
    xy = sample_segments(segments, 0.02)
    xy = xy[np.hypot(xy[:, 0] - truth[0], xy[:, 1] - truth[1]) <= range_m]
    c, s = math.cos(truth[2]), math.sin(truth[2])
    dx, dy = xy[:, 0] - truth[0], xy[:, 1] - truth[1]
    local = np.column_stack([c * dx + s * dy, -s * dx + c * dy])
    layers = [np.column_stack([local, np.full(len(local), z)]) for z in (0.0,) + tuple(heights)]
    return np.vstack(layers)


def make_local_map(points, odom_pose, stamp, views=3, frame='odom'):
    """A LocalMap of (N, 3) points in the base frame captured at odom_pose (x, y, yaw) in odom."""
    points = np.asarray(points, dtype='<f4').reshape(-1, 3)
    msg = LocalMap()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y = odom_pose[0], odom_pose[1]
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(odom_pose[2] / 2), math.cos(odom_pose[2] / 2)
    cloud = msg.cloud
    cloud.header.stamp = stamp
    cloud.header.frame_id = 'base_link'
    cloud.height, cloud.width = 1, len(points)
    cloud.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, n in enumerate('xyz')]
    cloud.point_step, cloud.row_step = 12, 12 * len(points)
    cloud.is_dense = bool(np.isfinite(points).all())
    cloud.data = points.tobytes()
    if len(points):
        msg.view_offsets = [len(points) * v // views for v in range(views)]
        msg.view_origins = [Point(0.1, 0.0, 1.0) for _ in range(views)]
    return msg


class LocalizationWatch:
    """Reports and localized poses by stamp, map -> odom broadcasts, and log messages of the manager."""

    def __init__(self):
        self.lock = threading.Lock()
        self.reports = {}
        self.poses = {}
        self.tf = []  # (TransformStamped, rospy time at receipt)
        self.logs = []
        self.subs = [rospy.Subscriber('/registration_report', RegistrationReport, self._on_report, queue_size=20),
                     rospy.Subscriber('/localized_pose', PoseWithCovarianceStamped, self._on_pose, queue_size=20),
                     rospy.Subscriber('/tf', TFMessage, self._on_tf, queue_size=100),
                     rospy.Subscriber('/rosout', Log, self._on_log, queue_size=100)]

    def _on_report(self, msg):
        with self.lock:
            self.reports[msg.header.stamp.to_nsec()] = msg

    def _on_pose(self, msg):
        with self.lock:
            self.poses[msg.header.stamp.to_nsec()] = msg

    def _on_tf(self, msg):
        now = rospy.Time.now()
        with self.lock:
            for t in msg.transforms:
                if t.header.frame_id == 'map' and t.child_frame_id == 'odom':
                    self.tf.append((t, now))

    def _on_log(self, msg):
        with self.lock:
            self.logs.append(msg)

    def report(self, stamp, timeout_s=10.0):
        return wait_for(lambda: self._get(self.reports, stamp), timeout_s)

    def pose(self, stamp, timeout_s=5.0):
        return wait_for(lambda: self._get(self.poses, stamp), timeout_s)

    def _get(self, table, stamp):
        with self.lock:
            return table.get(stamp.to_nsec())

    def tf_count(self):
        with self.lock:
            return len(self.tf)

    def map_from_odom(self, after=None, timeout_s=5.0):
        """(x, y, yaw) of the latest map -> odom broadcast, waiting for one newer than the `after`-th."""
        after = self.tf_count() if after is None else after
        if not wait_for(lambda: self.tf_count() > after, timeout_s):
            return None
        with self.lock:
            t = self.tf[-1][0].transform
        return (t.translation.x, t.translation.y, yaw_of(t.rotation))

    def latest_tf(self):
        with self.lock:
            return self.tf[-1] if self.tf else None

    def log_with(self, words, min_level=Log.WARN, since=0, timeout_s=5.0):
        """The first log message from `since` on at min_level or worse that contains `words`, or None."""
        def find():
            with self.lock:
                for msg in self.logs[since:]:
                    if msg.level >= min_level and words in msg.msg:
                        return msg
            return None
        return wait_for(find, timeout_s)

    def log_count(self):
        with self.lock:
            return len(self.logs)


def assert_pose_near(test, actual, expected, tolerance_m, tolerance_rad, what):
    error_m = math.hypot(actual[0] - expected[0], actual[1] - expected[1])
    error_rad = abs(wrap(actual[2] - expected[2]))
    test.assertLess(error_m, tolerance_m, '%s: (%.4f, %.4f, %.3f deg) is %.4f m from (%.4f, %.4f, %.3f deg)' % (
        what, actual[0], actual[1], math.degrees(actual[2]), error_m, expected[0], expected[1],
        math.degrees(expected[2])))
    test.assertLess(error_rad, tolerance_rad, '%s: yaw off by %.3f deg' % (what, math.degrees(error_rad)))
