"""The main job for the exploration rostests: one explore_sim.launch run whose files stay in the test
results directory as artifacts."""
import json
import os
import sys

import rospkg

sys.path.insert(0, os.path.join(rospkg.RosPack().get_path('trinocular_nbv'), 'scripts'))
from explore_runner import run_explore_sim as run  # noqa: E402


def run_explore_sim(name, args, timeout_s):
    """Runs explore_sim.launch with `args`; returns (report, output directory). A failed run fails the test."""
    output_dir = os.path.join(rospkg.get_test_results_dir(), 'trinocular_nbv', name)
    print('%s: explore_sim.launch %s' % (name, ' '.join(args)))
    try:
        report = run(output_dir, args, timeout_s)
    except RuntimeError as e:
        raise AssertionError(str(e))
    print('%s: %s' % (name, json.dumps(report, sort_keys=True)))
    return report, output_dir
