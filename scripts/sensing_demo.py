#!/usr/bin/python3
"""Sensing-chain demo: sweeps the head at the start pose, measures range accuracy against the
simulator's true depth and draws the left image with its stripe peaks and a top view of the cloud
over the world. Writes sensing.png and sensing_report.json into ~output_dir."""
import json
import math
import os
import threading
import time

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import rosgraph  # noqa: E402
import rospy  # noqa: E402
import yaml  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

_TYPES = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}
RANGE_BINS_M = [(0.4, 1.0), (1.0, 2.0), (2.0, 3.0)]
# A point off its true depth by more than this fraction is a wrong match, not noise.
GROSS_ERROR_FRACTION = 0.05


def cloud_array(msg):
    dtype = np.dtype({'names': [f.name for f in msg.fields], 'formats': ['<' + _TYPES[f.datatype] for f in msg.fields],
                      'offsets': [f.offset for f in msg.fields], 'itemsize': msg.point_step})
    return np.frombuffer(msg.data, dtype=dtype, count=msg.width * msg.height)


def image_array(msg, dtype):
    row = np.frombuffer(msg.data, dtype=dtype).reshape(msg.height, -1)
    return row[:, :msg.width]


class Recorder:
    """Keeps the latest message of each topic, keyed by stamp where pairing matters."""

    def __init__(self):
        self.lock = threading.Lock()
        self.by_stamp = {'left': {}, 'depth': {}, 'points': {}}
        self.filtered = []
        self.joints = None
        self.info = None
        rospy.Subscriber('/trinocular/left/image_raw', Image, self.keep('left'), queue_size=2)
        rospy.Subscriber('/trinocular/left/depth_true', Image, self.keep('depth'), queue_size=2)
        rospy.Subscriber('/trinocular/points', PointCloud2, self.keep('points'), queue_size=2)
        rospy.Subscriber('/trinocular/points_filtered', PointCloud2, self.on_filtered, queue_size=2)
        rospy.Subscriber('/trinocular/left/camera_info', CameraInfo, self.on_info, queue_size=1)
        rospy.Subscriber('/joint_states', JointState, self.on_joints, queue_size=10)

    def keep(self, key):
        def callback(msg):
            with self.lock:
                store = self.by_stamp[key]
                store[msg.header.stamp.to_nsec()] = msg
                while len(store) > 10:
                    del store[min(store)]
        return callback

    def on_filtered(self, msg):
        with self.lock:
            self.filtered.append(msg)

    def on_info(self, msg):
        self.info = msg

    def on_joints(self, msg):
        self.joints = dict(zip(msg.name, msg.position))
        self.joints_stamp_ns = msg.header.stamp.to_nsec()

    def frames_after(self, stamp_ns):
        """(left image, true depth, raw cloud) triples stamped after stamp_ns."""
        with self.lock:
            common = set(self.by_stamp['left']) & set(self.by_stamp['depth']) & set(self.by_stamp['points'])
            return [(self.by_stamp['left'][s], self.by_stamp['depth'][s], self.by_stamp['points'][s])
                    for s in sorted(common) if s > stamp_ns]


def wait(predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not rospy.is_shutdown() and time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise RuntimeError('timed out after %.0f s' % timeout_s)


def depth_errors(points, depth, info):
    """Depth error of each point against the true depth at its pixel; points at depth edges are left out."""
    fx, cx, fy, cy = info.K[0], info.K[2], info.K[4], info.K[5]
    x, y, z = (points[k].astype(np.float64) for k in 'xyz')
    u, v = fx * x / z + cx, fy * y / z + cy
    u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
    inside = (u0 >= 0) & (v0 >= 0) & (u0 < depth.shape[1] - 1) & (v0 < depth.shape[0] - 1)
    u, v, u0, v0, z = u[inside], v[inside], u0[inside], v0[inside], z[inside]
    corners = np.stack([depth[v0, u0], depth[v0, u0 + 1], depth[v0 + 1, u0], depth[v0 + 1, u0 + 1]])
    smooth = np.all(np.isfinite(corners), axis=0) & (np.ptp(corners, axis=0) < 0.02 * np.nanmin(corners, axis=0))
    a, b = u - u0, v - v0
    truth = ((1 - a) * (1 - b) * corners[0] + a * (1 - b) * corners[1] + (1 - a) * b * corners[2]
             + a * b * corners[3])
    return z[smooth], (z - truth)[smooth], int(np.count_nonzero(~smooth))


def solids(world):
    """Footprints of walls (one box per segment) and obstacles, as in the simulator."""
    shapes = []
    for wall in world.get('walls', []):
        half = 0.5 * wall.get('thickness', 0.1)
        pts = np.asarray(wall['points'], float)
        for a, b in zip(pts[:-1], pts[1:]):
            d = (b - a) / np.linalg.norm(b - a)
            n = np.array([-d[1], d[0]])
            a, b = a - half * d, b + half * d
            shapes.append(('wall', np.array([a + half * n, b + half * n, b - half * n, a - half * n])))
    for obstacle in world.get('obstacles', []):
        shapes.append(('obstacle', np.asarray(obstacle['points'], float)))
    return shapes


def main():
    # Started beside the launch file, the master may not be up yet.
    wait(rosgraph.is_master_online, 60.0)
    rospy.init_node('sensing_demo')
    output_dir = os.path.abspath(rospy.get_param('~output_dir', 'demo_output'))
    world_file = rospy.get_param('~world_file')
    pans = rospy.get_param('~pan_positions_rad', [-2.4, -1.6, -0.8, 0.0, 0.8, 1.6, 2.4])
    os.makedirs(output_dir, exist_ok=True)
    with open(world_file) as f:
        world = yaml.safe_load(f)
    start = world['start']

    recorder = Recorder()
    pan_pub = rospy.Publisher('/head/pan/command', Float64, queue_size=1, latch=True)
    wait(lambda: recorder.info is not None and recorder.joints is not None, 120.0)

    z_all, e_all, edge_points = [], [], 0
    world_points = []
    front = None
    for pan in pans:
        pan_pub.publish(Float64(pan))
        wait(lambda: abs(recorder.joints['pan_joint'] - pan) < 1e-3, 60.0)
        # Stamps of the simulation, not this process's clock (which may not follow /clock yet).
        settled = recorder.joints_stamp_ns
        with recorder.lock:
            recorder.filtered = []
        frames = wait(lambda: recorder.frames_after(settled)[:2] if len(recorder.frames_after(settled)) >= 2
                      else None, 60.0)
        wait(lambda: len(recorder.filtered) >= 2, 60.0)
        for left, depth_msg, cloud in frames:
            z, e, edges = depth_errors(cloud_array(cloud), image_array(depth_msg, '<f4'), recorder.info)
            z_all.append(z)
            e_all.append(e)
            edge_points += edges
        if abs(pan) < 1e-6:
            front = (image_array(frames[0][0], np.uint8).copy(), cloud_array(frames[0][2]).copy())
        with recorder.lock:
            for msg in recorder.filtered[:2]:
                p = cloud_array(msg)
                c, s = math.cos(start[2]), math.sin(start[2])
                world_points.append(np.column_stack([start[0] + c * p['x'] - s * p['y'],
                                                     start[1] + s * p['x'] + c * p['y'], p['z']]))
        rospy.loginfo('pan %+.1f rad: %d points in the raw clouds', pan, sum(len(f[2].data) // f[2].point_step
                                                                               for f in frames))
    pan_pub.publish(Float64(0.0))

    z_all, e_all = np.concatenate(z_all), np.concatenate(e_all)
    gross = np.abs(e_all) > GROSS_ERROR_FRACTION * z_all
    report = {'world': world.get('name', os.path.basename(world_file)), 'points': int(len(e_all)),
              'points_at_depth_edges': edge_points, 'gross_errors': int(gross.sum()),
              'gross_error_fraction': float(gross.mean()), 'bins': []}
    lines = ['range accuracy against the true depth (%s, %d points of a %d-position pan sweep; %d at depth edges '
             'left out)' % (report['world'], len(e_all), len(pans), edge_points),
             '  range [m]    points   bias [mm]   std [mm]   robust std [mm]   gross errors',
             '  (bias and std without the gross errors, off by more than %d %% of the depth)'
             % (100 * GROSS_ERROR_FRACTION)]
    for lo, hi in RANGE_BINS_M:
        sel = (z_all >= lo) & (z_all < hi)
        if not np.any(sel):
            continue
        e = e_all[sel & ~gross]
        entry = {'min_range_m': lo, 'max_range_m': hi, 'points': int(sel.sum()), 'gross_errors': int(gross[sel].sum()),
                 'bias_m': float(np.mean(e)), 'std_m': float(np.std(e)),
                 'robust_std_m': float(1.4826 * np.median(np.abs(e - np.median(e))))}
        report['bins'].append(entry)
        lines.append('  %.1f - %.1f  %8d   %+9.2f   %8.2f   %15.2f   %6d (%.2f %%)'
                     % (lo, hi, entry['points'], 1e3 * entry['bias_m'], 1e3 * entry['std_m'],
                        1e3 * entry['robust_std_m'], entry['gross_errors'], 100.0 * entry['gross_errors'] / entry['points']))

    figure, (ax_image, ax_top) = plt.subplots(1, 2, figsize=(16, 6.5), gridspec_kw={'width_ratios': [1.1, 1]})
    image, points = front
    info = recorder.info
    u = info.K[0] * points['x'] / points['z'] + info.K[2]
    v = info.K[4] * points['y'] / points['z'] + info.K[5]
    ax_image.imshow(image, cmap='gray', vmin=0, vmax=255)
    ax_image.scatter(u, v, c=points['stripe'], cmap='hsv', s=1.5, linewidths=0)
    ax_image.set_title('left image at pan 0, with the stripe peaks of accepted pairs (colour: stripe index)')
    ax_image.set_axis_off()
    for kind, shape in solids(world):
        ax_top.fill(shape[:, 0], shape[:, 1], color='0.25' if kind == 'wall' else '0.6', zorder=1)
    cloud = np.concatenate(world_points)
    scatter = ax_top.scatter(cloud[:, 0], cloud[:, 1], c=cloud[:, 2], cmap='viridis', s=2.0, zorder=2,
                             linewidths=0)
    ax_top.plot(start[0], start[1], 'ro', zorder=3)
    ax_top.arrow(start[0], start[1], 0.4 * math.cos(start[2]), 0.4 * math.sin(start[2]), color='r',
                 head_width=0.1, zorder=3)
    ax_top.set_aspect('equal')
    ax_top.set_xlabel('x [m]')
    ax_top.set_ylabel('y [m]')
    ax_top.set_title('filtered cloud of a %d-position pan sweep over the world (colour: height)' % len(pans))
    figure.colorbar(scatter, ax=ax_top, label='height [m]')
    figure.tight_layout()
    picture = os.path.join(output_dir, 'sensing.png')
    figure.savefig(picture, dpi=110)
    with open(os.path.join(output_dir, 'sensing_report.json'), 'w') as f:
        json.dump(report, f, indent=2)
    print('\n'.join(lines))
    print('picture: %s\nreport:  %s' % (picture, os.path.join(output_dir, 'sensing_report.json')))


if __name__ == '__main__':
    main()
