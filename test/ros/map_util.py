"""Helpers of the mapping rostests: synthetic LocalMap + RegistrationReport pairs, grid look-ups, and
watches of the mapping nodelet's outputs and diagnostics."""
import math
import threading

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import PointCloud2, PointField
from trinocular_nbv.msg import LocalMap, RegistrationReport

from cloud_util import wait_for

UNSEEN, EMPTY, OCCUPIED = -1, 0, 100


def make_cloud(points, frame='base_link'):
    """A PointCloud2 with float32 x, y, z from an (N, 3) array."""
    points = np.asarray(points, dtype='<f4').reshape(-1, 3)
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate('xyz')]
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.is_dense = bool(np.isfinite(points).all())
    msg.data = points.tobytes()
    return msg


def make_local_map(views, stamp):
    """A LocalMap from [(sensor origin (3,), points (N, 3)), ...] in the local frame."""
    msg = LocalMap()
    msg.header.stamp, msg.header.frame_id = stamp, 'odom'
    msg.pose.orientation.w = 1.0
    clouds = [np.asarray(p, dtype=float).reshape(-1, 3) for _, p in views]
    msg.cloud = make_cloud(np.vstack(clouds) if clouds else np.zeros((0, 3)))
    msg.cloud.header.stamp = stamp
    offset = 0
    for (origin, _), cloud in zip(views, clouds):
        msg.view_offsets.append(offset)
        msg.view_origins.append(Point(*origin))
        offset += len(cloud)
    return msg


def make_report(stamp, accepted=True, x=0.0, y=0.0, yaw=0.0, reason=''):
    """A RegistrationReport placing the local frame at (x, y, yaw) in the map frame."""
    msg = RegistrationReport()
    msg.header.stamp, msg.header.frame_id = stamp, 'map'
    msg.accepted, msg.reason = accepted, reason
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    msg.guess = msg.pose.pose
    return msg


def wall_view(wall_x=2.0, half_width=1.0, origin=(0.0, 0.0, 0.9)):
    """One view from `origin`: a dense wall at x = wall_x (y in +-half_width, z 0.3..1.5) and floor points
    (z = 0) between the sensor and the wall, as the stripes would sample them."""
    y, z = np.meshgrid(np.linspace(-half_width, half_width, 201), np.linspace(0.3, 1.5, 13))
    wall = np.column_stack([np.full(y.size, wall_x), y.ravel(), z.ravel()])
    # Floor points on rays from the sensor towards the wall, 0.4 m up to 0.1 m before it.
    azimuths = np.arctan2(np.linspace(-half_width, half_width, 41), wall_x - origin[0])
    ranges = np.linspace(0.4, wall_x - origin[0] - 0.1, 20)
    a, r = np.meshgrid(azimuths, ranges)
    floor = np.column_stack([origin[0] + (r * np.cos(a)).ravel(), origin[1] + (r * np.sin(a)).ravel(),
                             np.zeros(a.size)])
    return origin, np.vstack([wall, floor])


def cell_of(grid, x, y):
    info = grid.info
    return (int(math.floor((x - info.origin.position.x) / info.resolution)),
            int(math.floor((y - info.origin.position.y) / info.resolution)))


def state(grid, ix, iy):
    """The grid value of cell (ix, iy); unseen outside the grid."""
    if ix < 0 or iy < 0 or ix >= grid.info.width or iy >= grid.info.height:
        return UNSEEN
    return grid.data[iy * grid.info.width + ix]


def state_at(grid, x, y):
    return state(grid, *cell_of(grid, x, y))


def wall_near(grid, x, y=0.0):
    """True when one of the cells within a cell of (x, y) along x is occupied (a wall at x may fall on
    either side of a cell border)."""
    res = grid.info.resolution
    return OCCUPIED in [state_at(grid, x + dx * res, y) for dx in (-0.5, 0.5, 1.5)]


def as_array(grid):
    return np.array(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)


def same_grid(a, b):
    return (a.info.width == b.info.width and a.info.height == b.info.height and
            a.info.resolution == b.info.resolution and
            a.info.origin.position.x == b.info.origin.position.x and
            a.info.origin.position.y == b.info.origin.position.y and list(a.data) == list(b.data))


class MappingWatch:
    """Records the mapping nodelet's map, map_updates, map_metadata, diagnostics and log messages."""

    def __init__(self, ns='', status_name='mapping: mapping'):
        self.lock = threading.Lock()
        self.maps, self.updates, self.metadata, self.logs = [], [], [], []
        self.status = None
        self.diagnostic_stamps = []
        self.status_name = status_name
        self.subs = [rospy.Subscriber(ns + '/map', OccupancyGrid, self._append(self.maps), queue_size=20),
                     rospy.Subscriber(ns + '/map_updates', OccupancyGridUpdate, self._append(self.updates),
                                      queue_size=20),
                     rospy.Subscriber(ns + '/map_metadata', MapMetaData, self._append(self.metadata), queue_size=20),
                     rospy.Subscriber('/rosout', Log, self._append(self.logs), queue_size=100),
                     rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=20)]
        self.static_map = rospy.ServiceProxy(ns + '/static_map', GetMap)

    def _append(self, target):
        def callback(msg):
            with self.lock:
                target.append(msg)
        return callback

    def _on_diagnostics(self, msg):
        with self.lock:
            self.diagnostic_stamps.append(msg.header.stamp)
            for s in msg.status:
                if s.name.endswith(self.status_name):
                    self.status = s

    def map_at(self, stamp, timeout_s=5.0):
        """The published map stamped `stamp`, or None."""
        def find():
            with self.lock:
                return next((m for m in self.maps if m.header.stamp == stamp), None)
        return wait_for(find, timeout_s)

    def update_at(self, stamp, timeout_s=5.0):
        def find():
            with self.lock:
                return next((u for u in self.updates if u.header.stamp == stamp), None)
        return wait_for(find, timeout_s)

    def latest_map(self):
        with self.lock:
            return self.maps[-1] if self.maps else None

    def value(self, key):
        """A value of the mapping diagnostics (a string), or None."""
        with self.lock:
            if self.status is None:
                return None
            return next((kv.value for kv in self.status.values if kv.key == key), None)

    def wait_value(self, key, expected, timeout_s=5.0):
        return wait_for(lambda: self.value(key) == str(expected), timeout_s)

    def wait_status_message(self, words, timeout_s=5.0):
        """True when a mapping diagnostic status whose message contains `words` arrives."""
        def find():
            with self.lock:
                return self.status is not None and words in self.status.message
        return wait_for(find, timeout_s)

    def log_containing(self, words, level=None, timeout_s=5.0):
        """The first /rosout message containing `words` (at `level` when given), or None."""
        def find():
            with self.lock:
                return next((m for m in self.logs if words in m.msg and (level is None or m.level == level)), None)
        return wait_for(find, timeout_s)

    def map_count(self):
        with self.lock:
            return len(self.maps)

    def clear(self):
        """Forgets the logs and the diagnostic status received so far."""
        with self.lock:
            del self.logs[:]  # in place: the subscriber callback holds this list
            self.status = None


class PairPublisher:
    """Publishes LocalMap + RegistrationReport pairs to the mapping nodelet."""

    def __init__(self, ns=''):
        self.local_map_pub = rospy.Publisher(ns + '/local_map', LocalMap, queue_size=10)
        self.report_pub = rospy.Publisher(ns + '/registration_report', RegistrationReport, queue_size=10)

    def connected(self):
        return self.local_map_pub.get_num_connections() > 0 and self.report_pub.get_num_connections() > 0

    def publish(self, local_map, report):
        self.local_map_pub.publish(local_map)
        self.report_pub.publish(report)
        return local_map.header.stamp
