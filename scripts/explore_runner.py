"""Runs the main job, launch/explore_sim.launch, as a user does (its own roslaunch on a free master port)
and returns its report.json. Used by the exploration rostests and the exploration benchmark."""
import json
import os
import socket
import subprocess


def free_port():
    with socket.socket() as s:
        s.bind(('localhost', 0))
        return s.getsockname()[1]


def run_explore_sim(output_dir, args, timeout_s):
    """Runs explore_sim.launch with the launch arguments `args` (name:=value strings), leaving its files and
    launch.log in output_dir; returns the report. Raises RuntimeError when the run leaves no report."""
    # The launch's nodes run in ~/.ros: a relative directory would be theirs, not the caller's.
    output_dir = os.path.abspath(output_dir)
    os.makedirs(output_dir, exist_ok=True)
    report_path = os.path.join(output_dir, 'report.json')
    if os.path.exists(report_path):
        os.remove(report_path)
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % port)
    command = ['roslaunch', '-p', str(port), 'trinocular_nbv', 'explore_sim.launch',
               'output_dir:=%s' % output_dir] + list(args)
    log_path = os.path.join(output_dir, 'launch.log')
    with open(log_path, 'w') as log:
        try:
            subprocess.run(command, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            raise RuntimeError('%s did not end within %.0f s (%s)' % (' '.join(command), timeout_s, log_path))
    if not os.path.exists(report_path):
        raise RuntimeError('%s left no report.json (%s)' % (' '.join(command), log_path))
    with open(report_path) as f:
        return json.load(f)
