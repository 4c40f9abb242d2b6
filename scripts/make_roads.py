#!/usr/bin/env python3
"""Writes the two roads shipped as data (scenarios/roads/): a closed circuit surveyed in local
metres (CSV) and an open country road as a map would give it (GeoJSON LineString, WGS 84).

Both are drawn as straights joined by circular fillets, then sampled as data is: the survey every
~8 m with 3 cm of noise, the map's nodes every 10-40 m (denser in the curves), rounded to 1e-7
degrees. The spline alight fits through the points is not the drawn road: that is the point.
Run from the repository root: python3 scripts/make_roads.py
"""
import json
import math
import random

random.seed(18)


def filleted(vertices, radii, closed, step_line, step_arc):
    """Points along a polygon whose corners are rounded with the given radii."""
    n = len(vertices)
    corners = range(n) if closed else range(1, n - 1)
    pieces = []  # (start, end) of straights and arcs in order
    tangents = {}
    for i in corners:
        p, v, q = vertices[(i - 1) % n], vertices[i], vertices[(i + 1) % n]
        d1 = (v[0] - p[0], v[1] - p[1])
        d2 = (q[0] - v[0], q[1] - v[1])
        l1, l2 = math.hypot(*d1), math.hypot(*d2)
        d1 = (d1[0] / l1, d1[1] / l1)
        d2 = (d2[0] / l2, d2[1] / l2)
        turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], d1[0] * d2[0] + d1[1] * d2[1])
        r = radii[i]
        t = r * math.tan(abs(turn) / 2)
        a = (v[0] - d1[0] * t, v[1] - d1[1] * t)
        b = (v[0] + d2[0] * t, v[1] + d2[1] * t)
        side = 1 if turn > 0 else -1
        centre = (a[0] - d1[1] * r * side, a[1] + d1[0] * r * side)
        tangents[i] = (a, b, centre, r, turn)
    pts = []
    order = list(range(n)) if closed else list(range(n - 1))
    for i in order:
        j = (i + 1) % n
        start = tangents[i][1] if i in tangents else vertices[i]
        end = tangents[j][0] if j in tangents else vertices[j]
        length = math.hypot(end[0] - start[0], end[1] - start[1])
        k = max(1, round(length / step_line))
        for m in range(k):
            pts.append((start[0] + (end[0] - start[0]) * m / k, start[1] + (end[1] - start[1]) * m / k))
        if j in tangents:
            a, b, c, r, turn = tangents[j]
            a0 = math.atan2(a[1] - c[1], a[0] - c[0])
            k = max(2, round(abs(turn) * r / step_arc))
            for m in range(k):
                ang = a0 + turn * m / k
                pts.append((c[0] + r * math.cos(ang), c[1] + r * math.sin(ang)))
    if not closed:
        pts.append(vertices[-1])
    return pts


def circuit():
    vertices = [(-45, -30), (45, -30), (45, 25), (5, 25), (-5, 5), (-45, 5)]
    radii = [16, 14, 16, 12, 12, 14]
    pts = filleted(vertices, radii, True, 8.0, 6.0)
    with open("scenarios/roads/harbour-circuit.csv", "w") as f:
        f.write("# A closed circuit surveyed in local metres (east, north), one point every ~8 m\n")
        f.write("# with 3 cm of noise: straights of 60, 25, 19, 17, 8 and 5 m, corners of radius 12-16 m.\n")
        f.write("# Made by scripts/make_roads.py.\n")
        f.write("x,y\n")
        for x, y in pts:
            f.write(f"{x + random.gauss(0, 0.03):.2f},{y + random.gauss(0, 0.03):.2f}\n")


def country_road():
    # Local metres, then shifted so that the road's middle (by length) is the origin.
    vertices = [(-900, -420), (-450, -380), (-150, -120), (250, -160), (520, 160), (980, 230)]
    radii = [0, 120, 90, 100, 110, 0]
    pts = filleted(vertices, radii, False, 40.0, 12.0)
    arc = [0.0]
    for a, b in zip(pts, pts[1:]):
        arc.append(arc[-1] + math.hypot(b[0] - a[0], b[1] - a[1]))
    half = arc[-1] / 2
    i = next(k for k, s in enumerate(arc) if s >= half)
    u = (half - arc[i - 1]) / (arc[i] - arc[i - 1])
    mid = (pts[i - 1][0] + u * (pts[i][0] - pts[i - 1][0]), pts[i - 1][1] + u * (pts[i][1] - pts[i - 1][1]))
    lat0, lon0 = 24.2035, 55.6912
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    s = math.sin(math.radians(lat0))
    m = a * (1 - e2) / (1 - e2 * s * s) ** 1.5  # meridian radius
    n = a / math.sqrt(1 - e2 * s * s)  # prime vertical radius
    coords = []
    for x, y in pts:
        e, no = x - mid[0], y - mid[1]
        lat = lat0 + math.degrees(no / m)
        lon = lon0 + math.degrees(e / (n * math.cos(math.radians(lat0))))
        coords.append([round(lon, 7), round(lat, 7)])
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {
                    "name": "desert country road (illustrative)",
                    "origin_lat_deg": lat0,
                    "origin_lon_deg": lon0,
                    "note": "made by scripts/make_roads.py; the origin is the road's middle",
                },
                "geometry": {"type": "LineString", "coordinates": coords},
            }
        ],
    }
    with open("scenarios/roads/desert-road.geojson", "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print(f"desert road: {arc[-1]:.0f} m, {len(coords)} nodes")


circuit()
country_road()
