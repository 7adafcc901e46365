#!/usr/bin/python3
"""Writes the seed inputs of the fuzz harnesses (test/fuzz/corpus/<harness>/): valid inputs laid out as each
harness reads its bytes, for the fuzzer to mutate from. Run from anywhere; rewrites the generated seeds."""
import math
import os
import shutil
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def write(harness, name, data):
    d = os.path.join(HERE, 'corpus', harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), 'wb') as f:
        f.write(data)


def u8(v): return struct.pack('<B', v)
def u32(v): return struct.pack('<I', v)
def i32(v): return struct.pack('<i', v)
def f32(v): return struct.pack('<f', v)
def f64(v): return struct.pack('<d', v)
def blob(b): return u32(len(b)) + b


def stripe_row(cols, centres, amplitude=120.0, sigma=1.2, background=20.0):
    return [min(255, int(background + sum(amplitude * math.exp(-(u - c) ** 2 / (2 * sigma * sigma)) for c in centres)))
            for u in range(cols)]


def cloud(points, fields=(('x', 0), ('y', 4), ('z', 8))):
    out = u32(1) + u32(len(points)) + u8(len(fields))
    for name, offset in fields:
        # FuzzInput::pick(kFieldNames): x 0, y 1, z 2; datatype 7 is FLOAT32; count 1.
        out += u8({'x': 0, 'y': 1, 'z': 2}[name]) + u32(offset) + u8(7) + u8(1)
    data = b''.join(f32(x) + f32(y) + f32(z) for x, y, z in points)
    return out + u8(0) + u32(12) + u32(12 * len(points)) + u8(1) + blob(data)


def main():
    for world in sorted(os.listdir(os.path.join(HERE, '..', '..', 'worlds'))):
        if world.endswith('.yaml'):
            shutil.copy(os.path.join(HERE, '..', '..', 'worlds', world), os.path.join(HERE, 'corpus', 'world', world))

    rows, cols = 8, 64
    mono8 = b''.join(bytes(stripe_row(cols, [10.3 + r * 0.1, 30.7, 50.0])) for r in range(rows))
    write('stripe_detector', 'mono8_three_stripes', u8(rows) + u8(0) + u8(2) + mono8)
    mono16 = b''.join(b''.join(struct.pack('<H', 257 * v) for v in stripe_row(cols, [20.5])) for _ in range(rows))
    write('stripe_detector', 'mono16_one_stripe', u8(rows) + u8(1) + u8(3) + mono16)
    saturated = bytes(stripe_row(cols, [32.0], amplitude=400.0)) * 2
    write('stripe_detector', 'mono8_saturated', u8(2) + u8(0) + u8(2) + saturated)

    # validators: 0 image, 1 cloud, 2 local map, 3 grid (the first byte modulo 4).
    image = bytes(range(16))
    write('validators', 'image_mono8', u8(0) + u32(4) + u32(4) + u32(4) + u8(0) + u8(0) + blob(image))
    write('validators', 'image_rgb8', u8(0) + u32(2) + u32(2) + u32(6) + u8(3) + u8(0) + blob(bytes(range(12))))
    points = [(1.0, 0.5, 0.2), (2.0, -0.5, 0.3), (float('nan'), 0.0, 0.0), (1.5, 1.5, 1.0)]
    write('validators', 'cloud_xyz', u8(1) + cloud(points))
    views = u8(2) + u32(0) + f64(0.0) + f64(0.0) + f64(0.5) + u32(2) + f64(0.1) + f64(0.0) + f64(0.5)
    write('validators', 'local_map_two_views', u8(2) + cloud(points) + views + u8(0) + f64(0.0) + u8(1))
    cells = bytes([0] * 12 + [100] * 4 + [255] * 4)
    update = i32(1) + i32(1) + u32(2) + u32(2) + blob(bytes([0, 100, 0, 255]))
    write('validators', 'grid_and_update', u8(3) + f32(0.05) + u32(5) + u32(4) + f64(-1.0) + u8(1) + blob(cells)
          + update)

    write('planner_config', 'defaults', b'')
    write('planner_config', 'ahp_matrix', u8(0) + bytes(10) + u8(128) + bytes(4))
    write('planner_config', 'gain_distance_wide_range', u8(2) + bytes(10) + u8(0) + bytes(4) + bytes([200]) + bytes(3))


if __name__ == '__main__':
    main()
