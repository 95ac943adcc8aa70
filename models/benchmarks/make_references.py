#!/usr/bin/env python3
"""Write the closed-form reference solutions of the IFToMM benchmarks (README.md in this folder):

    pendulum_reference.csv     A01, P1 = (x, y) every 0.01 s over 10 s
    four_bar_2_reference.csv   A02 with N = 2, B0 = (x, y, vx, vy) every 0.01 s over 10 s
    four_bar_40_reference.csv  A02 with N = 40, B0 = (x, y, vx, vy) every 0.05 s over 20 s

    python3 models/benchmarks/make_references.py

Python 3, standard library only (IEEE doubles), deterministic output. tests/benchmarks/test_iftomm.cpp
recomputes every file independently (the pendulum by its own Jacobi functions, the four-bars by
adaptive Gauss-Kronrod quadrature of the energy integral inverted by Newton) and requires
agreement to 1e-12.

Both problems are solved by Jacobi elliptic functions, evaluated by the arithmetic-geometric mean
(descending Landen transformation, Abramowitz & Stegun 16.4 and 17.6; DLMF 19.8.1, 22.20(ii)):
for parameter m = k^2,
    a0 = 1, b0 = sqrt(1 - m), c0 = sqrt(m);  a_n = (a + b)/2, b_n = sqrt(a b), c_n = (a - b)/2
until c_N < 1e-15 a_N (the next one would be ~1e-30); then K(m) = pi / (2 a_N), phi_N = 2^N a_N u and
    phi_{n-1} = (phi_n + asin(c_n / a_n * sin(phi_n))) / 2,
am(u|m) = phi_0, sn = sin(phi_0), cn = cos(phi_0), dn = sqrt(1 - m sn^2).
The iteration converges quadratically (5-6 steps here); the results are accurate to a few ulps
after reducing u by whole periods (am(u + 2K) = am(u) + pi).

A01 pendulum (mass m on a massless rod l, released at rest horizontal, P1 = (l, 0), gravity -y):
with phi the angle from the downward vertical (phi0 = pi/2), w0 = sqrt(g/l) and
k = sin(phi0/2) = 1/sqrt(2),
    sin(phi/2) = k sn(K - w0 t | k^2),  cos(phi/2) = dn(K - w0 t | k^2)
    x = l sin(phi) = 2 l k sn dn,  y = -l cos(phi) = -l (1 - 2 k^2 sn^2).

A02 N four-bar on the parallelogram branch: every crank has the same angle theta about +z
(tip of crank k at (k - sin(theta), cos(theta))) and the couplers translate with the tips, so
    T = 1/2 J theta'^2,  J = (N + 1) m L^2 / 3 + N m L^2   (cranks about their pins, couplers at the tip speed)
    V = g c cos(theta),  c = m L ((N + 1)/2 + N)              (crank COMs at L/2, couplers at L)
and energy gives theta'^2 = w0^2 + A sin^2(theta/2), A = 4 g c / J, w0 = 1 rad/s (crank rate
-1 rad/s: B0 moves at +1 m/s). The cranks turn over for ever (theta' never vanishes). With
beta = theta/2 + pi/2 ... in closed form
    theta(t) = pi - 2 am(K + W t | k^2),  W = sqrt(w0^2 + A) / 2,  k^2 = A / (w0^2 + A),
    theta'(t) = -2 W dn(K + W t | k^2),
    B0 = (-sin theta, cos theta),  dB0/dt = theta' (-cos theta, -sin theta).
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
G = 9.81


def _agm_table(m):
    a, b, c = 1.0, math.sqrt(1.0 - m), math.sqrt(m)
    table = [(a, c)]
    while abs(c) > 1e-15 * a:  # c_{n+1} = c_n^2 / (4 a_{n+1}): the next term would be below 1e-30
        a, b, c = 0.5 * (a + b), math.sqrt(a * b), 0.5 * (a - b)
        table.append((a, c))
        if len(table) > 40:
            raise RuntimeError("AGM did not converge")
    return table


def ellipk(m):
    """Complete elliptic integral of the first kind K(m), m = k^2 < 1."""
    return math.pi / (2.0 * _agm_table(m)[-1][0])


def jacobi(u, m):
    """(sn, cn, dn, am) of u for parameter m = k^2 (0 <= m < 1)."""
    table = _agm_table(m)
    K = math.pi / (2.0 * table[-1][0])
    # am(u + 2K) = am(u) + pi: reduce by whole half-periods first.
    n = math.floor(u / (2.0 * K) + 0.5)
    ur = u - 2.0 * K * n
    N = len(table) - 1
    phi = (2.0 ** N) * table[-1][0] * ur
    phis = [phi]
    for i in range(N, 0, -1):
        a, c = table[i]
        phi = 0.5 * (phi + math.asin(c / a * math.sin(phi)))
        phis.append(phi)
    phi0 = phis[-1]
    sn, cn = math.sin(phi0), math.cos(phi0)
    # dn = sqrt(1 - m sn^2) >= sqrt(1 - m) > 0: well conditioned everywhere, unlike the textbook
    # cn / cos(phi_1 - phi_0), which is 0/0 where cn = 0 (the pendulum's release point).
    dn = math.sqrt(1.0 - m * sn * sn)
    sign = -1.0 if n % 2 else 1.0  # sn(u + 2K) = -sn(u), cn likewise, dn unchanged
    return sign * sn, sign * cn, dn, phi0 + math.pi * n


def pendulum(t, l=1.0, g=G):
    k2 = 0.5  # k = sin(45 deg)
    k = math.sqrt(k2)
    w0 = math.sqrt(g / l)
    K = ellipk(k2)
    sn, cn, dn, _ = jacobi(K - w0 * t, k2)
    return 2.0 * l * k * sn * dn, -l * (1.0 - 2.0 * k2 * sn * sn)


def four_bar_constants(n, w0=1.0, g=G):
    J = (n + 1) / 3.0 + n
    c = (n + 1) / 2.0 + n
    A = 4.0 * g * c / J
    return J, c, A, 0.5 * math.sqrt(w0 * w0 + A), A / (w0 * w0 + A)


def four_bar(t, n):
    """theta, theta', and B0 = (x, y, vx, vy) at time t."""
    _, _, _, W, k2 = four_bar_constants(n)
    K = ellipk(k2)
    _, _, dn, am = jacobi(K + W * t, k2)
    theta = math.pi - 2.0 * am
    rate = -2.0 * W * dn
    s, c = math.sin(theta), math.cos(theta)
    return theta, rate, (-s, c, -c * rate, -s * rate)


def times(every, duration):
    n = int(round(duration / every))
    return [i * every for i in range(n + 1)]


def write(name, header, rows):
    path = os.path.join(HERE, name)
    with open(path, "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(["%.10g" % r[0]] + ["%.17g" % (x + 0.0) for x in r[1:]]) + "\n")
    print(f"wrote {path} ({len(rows)} rows)")


def self_check():
    # Energy of the pendulum solution and of the four-bar solution, and the four-bar's t(theta) by
    # composite Gauss-Legendre quadrature at one point (the test does it properly).
    for t in (0.0, 0.37, 3.1, 9.99):
        x, y = pendulum(t)
        assert abs(x * x + y * y - 1.0) < 1e-14, (t, x, y)
    for n in (2, 40):
        J, c, A, W, k2 = four_bar_constants(n)
        for t in (0.0, 0.5, 1.7, 13.3):
            theta, rate, _ = four_bar(t, n)
            e = 0.5 * J * rate * rate + G * c * math.cos(theta)
            assert abs(e - (0.5 * J + G * c)) < 1e-11 * (0.5 * J + G * c), (n, t, e)
        theta, _, _ = four_bar(0.8, n)
        xg = [-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640]
        wg = [0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891]
        panels, total = 200, 0.0
        h = theta / panels
        for p in range(panels):
            mid = (p + 0.5) * h
            for xi, wi in zip(xg, wg):
                th = mid + 0.5 * h * xi
                total += 0.5 * h * wi / math.sqrt(1.0 + A * math.sin(0.5 * th) ** 2)
        assert abs(-total - 0.8) < 1e-12, (n, -total)


def main():
    self_check()
    write("pendulum_reference.csv", ["t", "P1.x", "P1.y"], [(t,) + pendulum(t) for t in times(0.01, 10.0)])
    for n, every, duration in ((2, 0.01, 10.0), (40, 0.05, 20.0)):
        write(f"four_bar_{n}_reference.csv", ["t", "B0.x", "B0.y", "B0.vx", "B0.vy"],
              [(t,) + four_bar(t, n)[2] for t in times(every, duration)])


if __name__ == "__main__":
    main()
