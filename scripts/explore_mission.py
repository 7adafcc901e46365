#!/usr/bin/python3
"""Runs one exploration in the simulator and leaves its results in ~output_dir: report.json, map.yaml +
map.pgm + map.bt (the mapping nodelet's save), exploration.png (the map, the path, the numbered views, the
last candidates) and coverage.png (coverage against path length). Started by explore_sim.launch; the launch
ends when this node does."""
import bisect
import json
import math
import os
import statistics
import sys
import time

import actionlib
import matplotlib
import numpy as np
import rospy
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import String

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from world_util import coverage, false_free, load_world  # noqa: E402
from trinocular_nbv.msg import (ExploreAction, ExploreGoal, ExploreResult,  # noqa: E402
                                RegistrationReport, ViewCandidateArray)
from trinocular_nbv.srv import SaveMap  # noqa: E402

REASONS = {getattr(ExploreResult, name): name.lower() for name in
           ('TARGET_REACHED', 'COMPLETE', 'NO_REACHABLE_VIEW', 'VIEW_BUDGET', 'PATH_BUDGET', 'TIME_BUDGET',
            'CANCELLED', 'FAILED')}


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class Mission:
    def __init__(self):
        self.world_path = rospy.get_param('~world')
        self.world = load_world(self.world_path)
        self.output_dir = os.path.abspath(rospy.get_param('~output_dir'))
        mode = rospy.get_param('~mode', '')
        self.target = self.world.get('target') if mode != 'full' else None
        if mode == 'target' and self.target is None:
            rospy.logwarn('mode target, but the world has no target: full exploration')
        self.strategy = rospy.get_param('~strategy', 'fuzzy')
        self.w1, self.w2 = rospy.get_param('~w1', 0.5), rospy.get_param('~w2', 0.5)
        self.max_views = rospy.get_param('~max_views', 60)
        self.max_time_s = rospy.get_param('~max_time_s', 3600.0)
        self.true_times, self.true_poses = [], []
        self.path_length = 0.0
        self.errors = []          # position error [m] of every accepted registration
        self.sweeps = []          # kinds of the sweeps asked for and not yet registered: 'view' or 'stop'
        self.registrations = []   # every registration: kind, registered x, y, error [m] (accepted only)
        self.planning_ms = []
        self.last_candidates = None
        self.coverage_curve = []  # (path length [m], views, coverage)
        self.last_map = None
        rospy.Subscriber('sim/true_pose', PoseStamped, self.on_true_pose, queue_size=50)
        rospy.Subscriber('exploration/state', String, self.on_state, queue_size=10)
        rospy.Subscriber('registration_report', RegistrationReport, self.on_report, queue_size=10)
        rospy.Subscriber('planner/candidates', ViewCandidateArray, self.on_candidates, queue_size=10)
        rospy.Subscriber('map', OccupancyGrid, self.on_map, queue_size=1)

    def on_true_pose(self, msg):
        p = msg.pose.position
        if self.true_poses:
            last = self.true_poses[-1]
            step = math.hypot(p.x - last[0], p.y - last[1])
            if step < 1.0:
                self.path_length += step
        self.true_times.append(msg.header.stamp.to_sec())
        self.true_poses.append((p.x, p.y, yaw_of(msg.pose.orientation)))

    def true_pose_at(self, t):
        i = bisect.bisect_left(self.true_times, t)
        if not self.true_times:
            return None
        i = min(max(i, 0), len(self.true_times) - 1)
        return self.true_poses[i]

    def on_state(self, msg):
        # The executive says "scanning" before a view's sweep, "localizing" before a stop's on the way.
        if msg.data in ('scanning', 'localizing'):
            self.sweeps.append('view' if msg.data == 'scanning' else 'stop')

    def on_report(self, msg):
        p = msg.pose.pose.position
        kind = self.sweeps.pop(0) if self.sweeps else 'view'
        truth = self.true_pose_at(msg.header.stamp.to_sec())
        error = None
        if msg.accepted and truth is not None:
            error = math.hypot(p.x - truth[0], p.y - truth[1])
            self.errors.append(error)
        self.registrations.append({'kind': kind, 'x': round(p.x, 3), 'y': round(p.y, 3),
                                   'error_m': round(error, 4) if error is not None else None})

    @property
    def views(self):
        return [(r['x'], r['y']) for r in self.registrations if r['kind'] == 'view']

    def on_candidates(self, msg):
        self.planning_ms.append(msg.planning_time_ms)
        self.last_candidates = msg

    def on_map(self, msg):
        self.last_map = msg
        self.coverage_curve.append((self.path_length, len(self.views), coverage(self.world, msg)))

    def run(self):
        client = actionlib.SimpleActionClient('explore', ExploreAction)
        if not client.wait_for_server(rospy.Duration(60.0)):
            rospy.logfatal('the explore action did not come up')
            return 1
        goal = ExploreGoal(max_views=self.max_views, max_time_s=self.max_time_s)
        if self.target is not None:
            goal.has_target = True
            goal.target = Point(self.target[0], self.target[1], 0.0)
        wall_start, sim_start = time.monotonic(), rospy.Time.now().to_sec()
        rospy.loginfo('exploring %s (%s, %s, w1 %.2f, w2 %.2f)', self.world.get('name', self.world_path),
                      'target %s' % self.target if self.target else 'full', self.strategy, self.w1, self.w2)
        client.send_goal(goal)
        client.wait_for_result()
        result = client.get_result()
        wall_time, sim_time = time.monotonic() - wall_start, rospy.Time.now().to_sec() - sim_start
        rospy.sleep(1.0)  # the last map

        os.makedirs(self.output_dir, exist_ok=True)
        saved = rospy.ServiceProxy('mapping/save_map', SaveMap)(os.path.join(self.output_dir, 'map'))
        if not saved.success:
            rospy.logerr('map not saved: %s', saved.message)
        grid = self.last_map
        wrong, free = false_free(self.world, grid) if grid else (0, 0)
        reached = result is not None and result.reason == ExploreResult.TARGET_REACHED
        # Path and views when the map first covered 95 % of the world (None: never).
        to_95 = next(((length, views) for length, views, c in self.coverage_curve if c >= 0.95), None)
        report = {
            'world': self.world.get('name', os.path.basename(self.world_path)),
            'world_file': self.world_path,
            'strategy': self.strategy, 'w1': self.w1, 'w2': self.w2,
            'mode': 'target' if self.target is not None else 'full',
            'target': self.target,
            'views': int(result.views) if result else len(self.views),
            'localization_stops': int(result.localization_stops) if result else None,
            'path_length_m': round(self.path_length, 3),
            'coverage': round(coverage(self.world, grid), 4) if grid else 0.0,
            'free_cells': free, 'false_free_cells': wrong,
            'false_free_fraction': round(wrong / free, 5) if free else 0.0,
            'target_reached': reached,
            'reason': REASONS.get(result.reason, 'unknown') if result else 'no result',
            'message': result.message if result else '',
            'localization_max_error_m': round(max(self.errors), 4) if self.errors else None,
            'localization_rmse_m': round(math.sqrt(sum(e * e for e in self.errors) / len(self.errors)), 4)
            if self.errors else None,
            'path_length_to_95_m': round(to_95[0], 3) if to_95 else None,
            'views_to_95': to_95[1] if to_95 else None,
            'planning_time_ms_median': round(statistics.median(self.planning_ms), 2) if self.planning_ms else None,
            'sim_time_s': round(sim_time, 1), 'wall_time_s': round(wall_time, 1),
            'registrations': self.registrations,
            'coverage_curve': [[round(length, 3), views, round(c, 4)] for length, views, c in self.coverage_curve],
        }
        with open(os.path.join(self.output_dir, 'report.json'), 'w') as f:
            json.dump(report, f, indent=2)
        if grid:
            self.draw_exploration(grid, os.path.join(self.output_dir, 'exploration.png'))
        self.draw_coverage(os.path.join(self.output_dir, 'coverage.png'))
        rospy.loginfo('exploration %s: %d views, %.1f m, coverage %.3f, false free %d of %d; results in %s',
                      report['reason'], report['views'], self.path_length, report['coverage'], wrong, free,
                      self.output_dir)
        print('results: %s (report.json, map.yaml, map.pgm, map.bt, exploration.png, coverage.png)' %
              self.output_dir)
        return 0

    def draw_exploration(self, grid, path):
        info = grid.info
        data = np.array(grid.data, dtype=np.int8).reshape(info.height, info.width)
        image = np.full(data.shape, 0.8)
        image[data == 0], image[data == 100] = 1.0, 0.0
        extent = [info.origin.position.x, info.origin.position.x + info.width * info.resolution,
                  info.origin.position.y, info.origin.position.y + info.height * info.resolution]
        fig, ax = plt.subplots(figsize=(10, 10 * info.height / max(info.width, 1) + 1))
        ax.imshow(image, cmap='gray', vmin=0, vmax=1, origin='lower', extent=extent, interpolation='nearest')
        if self.true_poses:
            xy = np.array(self.true_poses)[:, :2]
            ax.plot(xy[:, 0], xy[:, 1], '-', color='tab:blue', linewidth=1.5, label='path (true)')
        stops = [(r['x'], r['y']) for r in self.registrations if r['kind'] == 'stop']
        if stops:
            ax.plot([x for x, _ in stops], [y for _, y in stops], '.', color='tab:grey', markersize=4,
                    label='localization stops')
        for k, (x, y) in enumerate(self.views):
            ax.plot(x, y, 'o', color='tab:red', markersize=5, label='views' if k == 0 else None)
            ax.annotate(str(k + 1), (x, y), textcoords='offset points', xytext=(4, 4), fontsize=8, color='tab:red')
        if self.last_candidates is not None:
            kept = [c for c in self.last_candidates.candidates if not c.rejected]
            best = max([c.score for c in kept], default=1.0) or 1.0
            for k, c in enumerate(kept):
                ax.arrow(c.pose.x, c.pose.y, 0.25 * math.cos(c.pose.theta), 0.25 * math.sin(c.pose.theta),
                         width=0.02, color=plt.cm.viridis(c.score / best), label='last candidates' if k == 0 else None)
        if self.target is not None:
            ax.plot(self.target[0], self.target[1], '*', color='tab:orange', markersize=14, label='target')
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.set_title('%s: %s (w1 %.2f, w2 %.2f), %d views' % (self.world.get('name', ''), self.strategy, self.w1,
                                                               self.w2, len(self.views)))
        ax.legend(loc='upper right', fontsize=8)
        fig.savefig(path, dpi=100, bbox_inches='tight')
        plt.close(fig)

    def draw_coverage(self, path):
        fig, ax = plt.subplots(figsize=(6, 4))
        if self.coverage_curve:
            curve = np.array(self.coverage_curve)
            ax.plot(curve[:, 0], curve[:, 2], '.-')
        ax.set_xlabel('path length [m]')
        ax.set_ylabel('coverage')
        ax.set_ylim(0.0, 1.0)
        ax.grid(True)
        ax.set_title('coverage against path length')
        fig.savefig(path, dpi=100, bbox_inches='tight')
        plt.close(fig)


if __name__ == '__main__':
    rospy.init_node('explore_mission')
    sys.exit(Mission().run())
