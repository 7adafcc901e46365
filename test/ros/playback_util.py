"""Shared by the rostests that replay a bag through launch/playback.launch on a ROS master of their own."""
import json
import os
import signal
import socket
import subprocess
import sys


def free_port():
    with socket.socket() as s:
        s.bind(('localhost', 0))
        return s.getsockname()[1]


def inbound_topics(master, node):
    """Topics on which `node` has a live connection from a publisher (its XML-RPC bus info)."""
    from xmlrpc.client import ServerProxy
    try:
        _, _, connections = ServerProxy(master.lookupNode(node)).getBusInfo(master.caller_id)
    except Exception:  # not there yet
        return set()
    return {c[4] for c in connections if c[2] == 'i' and (len(c) < 6 or c[5])}


def run_playback_probe(launch_args, probe_command, probe_out, log_path, timeout_s):
    """Starts playback.launch with launch_args on a fresh master, runs probe_command (argv) under it until it
    exits or timeout_s pass, stops the playback and returns the JSON the probe wrote to probe_out."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % port)
    with open(log_path, 'w') as log:
        playback = subprocess.Popen(['roslaunch', '-p', str(port), 'trinocular_nbv', 'playback.launch'] + launch_args,
                                    env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            subprocess.run([sys.executable] + probe_command, env=env, timeout=timeout_s, check=False)
        finally:
            playback.send_signal(signal.SIGINT)
            try:
                playback.wait(60)
            except subprocess.TimeoutExpired:
                playback.kill()
    with open(probe_out) as f:
        return json.load(f)
