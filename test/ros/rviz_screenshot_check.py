#!/usr/bin/python3
"""RViz with rviz/exploration.rviz during an exploration. Every enabled display's topic must be published with
the display's message type. Then RViz runs under Xvfb (on a display Xvfb picks) while the robot explores with a
small view budget; after it, ImageMagick's import takes a screenshot, kept as rviz_exploration.png next to the
test results. RViz must have logged no ERROR or FATAL line (but a known one of RViz itself, below) and the
picture must show the map, not a blank view: hardly any background left, and at least three chromatic colours
over large areas (the map's unknown and free cells, the occupied cells, voxels and markers; the interface is
neutral grey and white). The colours themselves are not checked: with software OpenGL (Mesa) RViz's map
palette shader fails to link and the map is drawn in other colours than its scheme's. The screenshot part is skipped, with the reason, when Xvfb,
import or rviz is not installed (scripts/install-deps installs them)."""
import os
import re
import shutil
import subprocess
import sys
import time
import unittest

import numpy as np
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402

# Message type of each display class that takes a topic.
DISPLAY_TYPES = {
    'rviz/Map': 'nav_msgs/OccupancyGrid',
    'rviz/Marker': 'visualization_msgs/Marker',
    'rviz/MarkerArray': 'visualization_msgs/MarkerArray',
    'rviz/PointCloud2': 'sensor_msgs/PointCloud2',
    'rviz/Path': 'nav_msgs/Path',
    'rviz/Pose': 'geometry_msgs/PoseStamped',
    'rviz/PoseWithCovariance': 'geometry_msgs/PoseWithCovarianceStamped',
    'rviz/GridCells': 'nav_msgs/GridCells',
}
BACKGROUND_RGB = (48, 48, 48)  # rviz/exploration.rviz
MAX_BACKGROUND_FRACTION = 0.05
CHROMATIC_SPREAD = 15        # a colour whose channels differ by this much is not interface grey
MIN_COLOUR_PIXELS = 2000
MIN_CHROMATIC_COLOURS = 3
# RViz 1.14 with OGRE 1.12 on Mesa: the map display's palette shader fails to link (ros2/rviz#463, the same
# code); RViz logs it once and draws the map with a wrong palette. Not ours to fix, so not counted.
KNOWN_RVIZ_ERRORS = re.compile(r'indexed_8bit_image')
ERROR_LINE = re.compile(r'\[ *(ERROR|FATAL) *\]')


def topic_displays(config):
    """(name, class, topic) of every enabled display of an RViz config that subscribes to a topic."""
    displays = config['Visualization Manager']['Displays']
    return [(d['Name'], d['Class'], d.get('Topic', d.get('Marker Topic')))
            for d in displays if d.get('Enabled', True) and ('Topic' in d or 'Marker Topic' in d)]


def read_rgb(png, convert):
    """The screenshot as an HxWx3 uint8 array, decoded by ImageMagick's convert (PPM on stdout)."""
    ppm = subprocess.run([convert, png, '-depth', '8', 'ppm:-'], check=True, stdout=subprocess.PIPE).stdout
    # One whitespace byte ends the header; the pixels may begin with bytes that look like whitespace.
    header = re.match(rb'P6\s+(\d+)\s+(\d+)\s+255\s', ppm)
    width, height = int(header.group(1)), int(header.group(2))
    return np.frombuffer(ppm, dtype=np.uint8, count=width * height * 3, offset=header.end()).reshape(height, width, 3)


def picture_content(rgb):
    """(fraction of background pixels, number of chromatic colours covering MIN_COLOUR_PIXELS or more)."""
    flat = rgb.reshape(-1, 3).astype(np.int16)
    background = np.all(np.abs(flat - np.array(BACKGROUND_RGB, dtype=np.int16)) <= 3, axis=1).mean()
    colours, counts = np.unique(flat, axis=0, return_counts=True)
    chromatic = (colours.max(axis=1) - colours.min(axis=1)) >= CHROMATIC_SPREAD
    return float(background), int(np.count_nonzero(chromatic & (counts >= MIN_COLOUR_PIXELS)))


class RvizScreenshotCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import rospy
        rospy.init_node('rviz_screenshot_check')
        cls.config_path = rospy.get_param('~config')
        with open(cls.config_path) as f:
            cls.config = yaml.safe_load(f)

    def test_1_every_display_topic_is_published_with_its_type(self):
        import rosgraph
        displays = topic_displays(self.config)
        self.assertGreaterEqual(len(displays), 8, displays)
        master = rosgraph.Master('/rviz_screenshot_check')

        def missing():
            published = dict(master.getTopicTypes())
            return [(name, topic, DISPLAY_TYPES.get(cls), published.get(topic)) for name, cls, topic in displays
                    if published.get(topic) != DISPLAY_TYPES.get(cls)]
        # The nodelets advertise their outputs when they load.
        wait_for(lambda: not missing(), 60.0, 0.5)
        self.assertEqual(missing(), [], '(display, topic, its type, the published type)')

    def test_2_rviz_shows_the_map_and_logs_no_error(self):
        import actionlib
        import rospkg
        import rospy
        from trinocular_nbv.msg import ExploreAction, ExploreGoal, ExploreResult

        tools = {name: shutil.which(name) for name in ('Xvfb', 'import', 'rviz')}
        absent = sorted(name for name, path in tools.items() if path is None)
        if absent:
            self.skipTest('%s not installed (Debian packages xvfb, imagemagick, rviz): no screenshot' %
                          ', '.join(absent))
        # The convert beside import: another one first on PATH may be a stand-in.
        convert = os.path.join(os.path.dirname(tools['import']), 'convert')
        artifacts = rospy.get_param('~artifact_dir', os.path.join(rospkg.get_test_results_dir(), 'trinocular_nbv'))
        os.makedirs(artifacts, exist_ok=True)
        screenshot = os.path.join(artifacts, 'rviz_exploration.png')
        rviz_log_path = os.path.join(artifacts, 'rviz_exploration.log')

        client = actionlib.SimpleActionClient('explore', ExploreAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(90.0)), 'no explore action')

        # Xvfb picks a free display and writes its number to the pipe.
        read_fd, write_fd = os.pipe()
        xvfb = subprocess.Popen([tools['Xvfb'], '-displayfd', str(write_fd), '-screen', '0', '1280x800x24',
                                 '-nolisten', 'tcp'], pass_fds=(write_fd,), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        os.close(write_fd)
        rviz = None
        try:
            with os.fdopen(read_fd) as pipe:
                number = pipe.readline().strip()
            self.assertTrue(number.isdigit(), 'Xvfb did not start')
            display = ':' + number
            env = dict(os.environ, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE='1')
            with open(rviz_log_path, 'w') as rviz_log:
                rviz = subprocess.Popen([tools['rviz'], '-d', self.config_path, '__name:=rviz_screenshot'], env=env,
                                        stdout=rviz_log, stderr=subprocess.STDOUT)
                self.assertTrue(wait_for(self._rviz_subscribed, 90.0, 0.5), 'rviz did not subscribe to /map')

                client.send_goal(ExploreGoal(max_views=rospy.get_param('~max_views', 2)))
                self.assertTrue(client.wait_for_result(rospy.Duration(240.0)), 'the exploration did not end')
                result = client.get_result()
                self.assertEqual(result.reason, ExploreResult.VIEW_BUDGET, result.message)
                time.sleep(rospy.get_param('~settle_s', 5.0))
                self.assertIsNone(rviz.poll(), 'rviz exited with %s' % rviz.poll())
                subprocess.run([tools['import'], '-display', display, '-window', 'root', screenshot], check=True,
                               timeout=60)
        finally:
            if rviz is not None and rviz.poll() is None:
                rviz.terminate()
                try:
                    rviz.wait(20)
                except subprocess.TimeoutExpired:
                    rviz.kill()
            xvfb.terminate()
            xvfb.wait(20)

        with open(rviz_log_path) as f:
            errors = [line.strip() for line in f if ERROR_LINE.search(line) and not KNOWN_RVIZ_ERRORS.search(line)]
        background, colours = picture_content(read_rgb(screenshot, convert))
        print('screenshot %s: background %.1f %% of the picture, %d chromatic colours over %d pixels each; rviz '
              'log %s: %d error lines' % (screenshot, 100.0 * background, colours, MIN_COLOUR_PIXELS, rviz_log_path,
                                          len(errors)))
        self.assertEqual(errors, [], 'rviz logged errors')
        self.assertLess(background, MAX_BACKGROUND_FRACTION, 'the view shows mostly background (no map?)')
        self.assertGreaterEqual(colours, MIN_CHROMATIC_COLOURS, 'the view shows no map (too few colours)')

    @staticmethod
    def _rviz_subscribed():
        import rosgraph
        subscribers = dict(rosgraph.Master('/rviz_screenshot_check').getSystemState()[1])
        return '/rviz_screenshot' in subscribers.get('/map', [])


if __name__ == '__main__':
    import rostest
    rostest.rosrun('trinocular_nbv', 'rviz_screenshot_check', RvizScreenshotCheck)
