"""World-file geometry for the exploration report and the rostests: solids as polygons and the map scores of
worlds/README.md (coverage, false free)."""
import math

import numpy as np
import yaml


def load_world(path):
    with open(path) as f:
        return yaml.safe_load(f)


def solids(world):
    """Every solid footprint as an (n, 2) array: one rectangle per wall segment, extended by half the
    thickness beyond both ends as the simulator renders it, and the obstacles."""
    polygons = []
    for wall in world.get('walls', []):
        half = 0.5 * wall.get('thickness', 0.1)
        points = np.array(wall['points'], dtype=float)
        for a, b in zip(points[:-1], points[1:]):
            direction = (b - a) / np.linalg.norm(b - a)
            normal = np.array([-direction[1], direction[0]]) * half
            a, b = a - direction * half, b + direction * half
            polygons.append(np.array([a + normal, b + normal, b - normal, a - normal]))
    for obstacle in world.get('obstacles', []):
        polygons.append(np.array(obstacle['points'], dtype=float))
    return polygons


def _inside_and_depth(polygon, points):
    """Whether each point lies inside the polygon, and its distance to the polygon's boundary."""
    inside = np.zeros(len(points), dtype=bool)
    depth = np.full(len(points), np.inf)
    x, y = points[:, 0], points[:, 1]
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        crosses = (a[1] > y) != (b[1] > y)
        with np.errstate(divide='ignore', invalid='ignore'):
            x_cross = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        inside ^= crosses & (x < x_cross)
        edge = b - a
        t = np.clip(((points - a) @ edge) / (edge @ edge), 0.0, 1.0)
        depth = np.minimum(depth, np.linalg.norm(points - (a + t[:, None] * edge), axis=1))
    return inside, depth


def grid_cells(grid, value):
    """Centres (n, 2) in the map frame of the cells of a nav_msgs/OccupancyGrid holding value."""
    info = grid.info
    data = np.array(grid.data, dtype=np.int8).reshape(info.height, info.width)
    iy, ix = np.nonzero(data == value)
    yaw = 2.0 * math.atan2(info.origin.orientation.z, info.origin.orientation.w)
    local = np.stack([(ix + 0.5) * info.resolution, (iy + 0.5) * info.resolution], axis=1)
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([info.origin.position.x, info.origin.position.y])


def false_free(world, grid):
    """(false free cells, free cells): free cells whose centre lies more than one cell deep in a solid."""
    free = grid_cells(grid, 0)
    wrong = np.zeros(len(free), dtype=bool)
    for polygon in solids(world):
        inside, depth = _inside_and_depth(polygon, free)
        wrong |= inside & (depth > grid.info.resolution)
    return int(wrong.sum()), len(free)


def distance_to_solids(world, points):
    """Distance of each 2D point to the nearest solid boundary (0 inside a solid)."""
    distance = np.full(len(points), np.inf)
    for polygon in solids(world):
        inside, depth = _inside_and_depth(polygon, points)
        distance = np.minimum(distance, np.where(inside, 0.0, depth))
    return distance


def _cell_of(grid, points):
    """(ix, iy) integer arrays of the grid cells holding points (axis-aligned grid)."""
    info = grid.info
    ix = np.floor((points[:, 0] - info.origin.position.x) / info.resolution).astype(int)
    iy = np.floor((points[:, 1] - info.origin.position.y) / info.resolution).astype(int)
    return ix, iy


def truth_free_cells(world, resolution):
    """Centres (n, 2) of the ground-truth free cells (worlds/README.md): a lattice of the given cell size over
    the world's extent, cells whose centre lies outside every solid and at least one cell from it, 4-connected
    to the start cell."""
    corners = np.concatenate(solids(world))
    lo = np.floor(corners.min(axis=0) / resolution) * resolution
    hi = np.ceil(corners.max(axis=0) / resolution) * resolution
    nx, ny = int(round((hi[0] - lo[0]) / resolution)), int(round((hi[1] - lo[1]) / resolution))
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny))
    centres = np.stack([lo[0] + (gx.ravel() + 0.5) * resolution, lo[1] + (gy.ravel() + 0.5) * resolution], axis=1)
    clear = (distance_to_solids(world, centres) >= resolution).reshape(ny, nx)
    start = world['start']
    sx, sy = int((start[0] - lo[0]) / resolution), int((start[1] - lo[1]) / resolution)
    reached = np.zeros_like(clear)
    if clear[sy, sx]:
        reached[sy, sx] = True
        frontier = [(sy, sx)]
        while frontier:
            y, x = frontier.pop()
            for ny_, nx_ in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
                if 0 <= ny_ < ny and 0 <= nx_ < nx and clear[ny_, nx_] and not reached[ny_, nx_]:
                    reached[ny_, nx_] = True
                    frontier.append((ny_, nx_))
    return centres[reached.ravel()]


def coverage(world, grid):
    """Fraction of the ground-truth free cells whose centre the map marks free."""
    truth = truth_free_cells(world, grid.info.resolution)
    if len(truth) == 0:
        return 0.0
    info = grid.info
    data = np.array(grid.data, dtype=np.int8).reshape(info.height, info.width)
    ix, iy = _cell_of(grid, truth)
    inside = (ix >= 0) & (iy >= 0) & (ix < info.width) & (iy < info.height)
    free = np.zeros(len(truth), dtype=bool)
    free[inside] = data[iy[inside], ix[inside]] == 0
    return float(free.mean())
