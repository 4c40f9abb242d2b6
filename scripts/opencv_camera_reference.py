"""OpenCV's projection and undistortion of points, as a reference for alight's camera models.

stdin: a model line (`pinhole` or `fisheye`), a line `fx fy cx cy`, a line of distortion
coefficients in OpenCV's order, then one point `x y z` (camera frame) per line.
stdout: per point `u v` (cv2.projectPoints / cv2.fisheye.projectPoints) and, for a pinhole,
the normalised `x y` that OpenCV's iterative undistortion recovers from that pixel.
"""
import sys

import cv2
import numpy as np


def main():
    lines = [l.split() for l in sys.stdin.read().splitlines() if l.strip()]
    model = lines[0][0]
    fx, fy, cx, cy = map(float, lines[1])
    d = np.array([float(v) for v in lines[2]], dtype=np.float64)
    pts = np.array([[float(v) for v in l] for l in lines[3:]], dtype=np.float64)
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], dtype=np.float64)
    rvec = np.zeros(3)
    tvec = np.zeros(3)
    if model == "fisheye":
        px, _ = cv2.fisheye.projectPoints(pts.reshape(-1, 1, 3), rvec, tvec, k, d)
        for u, v in px.reshape(-1, 2):
            print(f"{u:.17e} {v:.17e}")
        return
    px, _ = cv2.projectPoints(pts.reshape(-1, 1, 3), rvec, tvec, k, d)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)
    src = px.reshape(-1, 1, 2)
    if hasattr(cv2, "undistortPointsIter"):  # OpenCV 3.x / 4.x
        und = cv2.undistortPointsIter(src, k, d, None, None, criteria)
    else:  # OpenCV 5: undistortPoints takes the criteria
        und = cv2.undistortPoints(src, k, d, None, None, None, criteria)
    for (u, v), (x, y) in zip(px.reshape(-1, 2), und.reshape(-1, 2)):
        print(f"{u:.17e} {v:.17e} {x:.17e} {y:.17e}")


if __name__ == "__main__":
    main()
