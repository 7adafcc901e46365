"""Helpers shared by the Python rostests: PointCloud2 to numpy, waiting with wall-clock deadlines."""
import time

import numpy as np

_TYPES = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}


def cloud_to_array(msg):
    """Structured numpy array of a PointCloud2's named fields (copy-free view of msg.data)."""
    dtype = np.dtype({'names': [f.name for f in msg.fields],
                      'formats': ['<' + _TYPES[f.datatype] for f in msg.fields],
                      'offsets': [f.offset for f in msg.fields],
                      'itemsize': msg.point_step})
    return np.frombuffer(msg.data, dtype=dtype, count=msg.width * msg.height)


def wait_for(predicate, timeout_s, period_s=0.05):
    """Polls predicate until it is true or timeout_s of wall time passed; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(period_s)
