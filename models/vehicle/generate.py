#!/usr/bin/env python3
"""Generate the full-vehicle model files of loopsim (models/vehicle/).

Writes, next to this script:
  vehicle.urdf      20 bodies, 110 constraint rows (109 + the steering driver), 10 DOF
  vehicle_18.urdf   18 bodies (front tie rods as massless distance loops), 98 rows, 10 DOF
  meshes/*.obj      chassis body shell, glass, wheels (tyre with tread, 5-spoke rim)

Data: ../shared/vehicle/vehicle-data.md (section numbers below, tags [S] sourced, [D] derived,
[A] assumed), itself taken from Project Chrono (BSD-3-Clause): BMW E90 MacPherson front and
chassis, Chrono "Sedan" multilink rear shifted to the E90 rear track.

Python 3, standard library only, deterministic (same bytes on every run):
    python3 models/vehicle/generate.py
"""

import decimal
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MESH_DIR = os.path.join(HERE, "meshes")

# --------------------------------------------------------------------------------------------
# Small vector helpers (tuples)
# --------------------------------------------------------------------------------------------


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    return math.sqrt(dot(a, a))


def unit(a):
    n = norm(a)
    return (a[0] / n, a[1] / n, a[2] / n)


def mid(a, b):
    return mul(add(a, b), 0.5)


def lerp3(a, b, t):
    return add(a, mul(sub(b, a), t))


def mirror(p):
    """Left side -> right side: y -> -y (points and axis directions)."""
    return (p[0], -p[1], p[2])


def fmt(x):
    """15 significant digits, no exponent: loop origins, axes and lengths are exact to ~1e-16, so the
    design pose closes the loops to rounding, and the sourced values read as written."""
    x = float(x)
    s = "%.15g" % x
    if "e" in s:
        s = format(decimal.Decimal(s), "f")
    if s in ("-0", "0", "-0.0"):
        return "0"
    return s


def fmt6(x):
    """Six significant digits (visual geometry)."""
    s = "%.6g" % x
    if "e" in s:
        s = ("%.9f" % x).rstrip("0").rstrip(".")
    return "0" if s in ("-0", "0", "") else s


def v3(p):
    return " ".join(fmt(c) for c in p)


def v6(p):
    return " ".join(fmt6(c) for c in p)


# --------------------------------------------------------------------------------------------
# Data (vehicle-data.md), frame C: origin at the front-axle wheel-centre point at design ride
# height, x forward, y left, z up (ISO 8855). Left side; the right side is mirrored.
# --------------------------------------------------------------------------------------------

GROUND_Z = -0.305  # road plane in C at static load [D] (§1)

# §4.1 front McPherson hardpoints [S] (BMW_E90_MacPhersonStrut.cpp)
F = {
    "SPINDLE": (0.0, 0.750062, 0.0),
    "UPRIGHT": (0.0, 0.650062, 0.0),
    "LCA_F": (0.27051, 0.34544, -0.05969),
    "LCA_B": (-0.04318, 0.37338, -0.12573),
    "LCA_U": (0.02794, 0.66294, -0.10414),
    "STRUT_C": (-0.08382, 0.54102, 0.46863),
    "STRUT_U": (-0.00508, 0.61976, -0.00127),
    "TIEROD_C": (-0.2, 0.2, -0.05),
    "TIEROD_U": (-0.2, 0.574803759, -0.00127),
    "ARB": (0.13, 0.5, -0.0704),  # [D] ARB droplink point on the LCA
}

# §4.2 rear multilink hardpoints [S]+[D] (Sedan_MultiLink.cpp, y shifted by -0.0507)
R = {
    "SPINDLE": (-2.7572, 0.7493, 0.0),
    "UPRIGHT": (-2.7572, 0.7093, 0.0),
    "UA_F": (-2.6972, 0.3463, 0.0820),
    "UA_B": (-2.9142, 0.3073, 0.0620),
    "UA_U": (-2.7012, 0.6633, 0.1510),
    "LAT_C": (-2.7212, 0.1373, -0.1330),
    "LAT_U": (-2.7282, 0.6413, -0.0930),
    "TIEROD_C": (-3.0142, 0.1193, -0.1160),
    "TIEROD_U": (-2.9012, 0.6613, -0.0560),
    "TL_C": (-2.0342, 0.3983, -0.0720),
    "TL_U": (-2.7572, 0.6633, -0.1560),
    "SPRING_C": (-2.5762, 0.4403, 0.1100),
    "SPRING_L": (-2.5762, 0.3683, -0.1640),
    "SHOCK_C": (-2.5862, 0.4273, 0.3150),
    "SHOCK_L": (-2.5762, 0.4683, -0.1620),
}

# §4.2 universal-joint axes [S] (left side)
LAT_AXIS_CHASSIS = (-0.021990, -0.105472, 0.994179)
LAT_AXIS_LINK = (-0.978950, 0.204099, 0.0)
TL_AXIS_CHASSIS = (0.272, 0.962, 0.0)  # C++ sign (+0.272); the JSON file has -0.272
TL_AXIS_LINK = (0.0, 0.0, 1.0)

# §3 bodies: mass, CoM in C, inertia about the CoM in C-parallel axes
#   (ixx, iyy, izz, ixy, ixz, iyz), tensor convention (products are tensor elements).
BODIES = {
    # chassis: Ixz = 0 (see the URDF comment; §9.3)
    "chassis": (1442.1, (-1.371, -0.001, 0.206232), (572.0, 2487.0, 2768.0, 0.0, 0.0, 0.0), "[S] BMW_E90_Chassis.cpp"),
    "rack": (5.0, (-0.2, 0.0, -0.05), (0.07, 0.0001, 0.07, 0.0, 0.0, 0.0), "[A] (Chrono E90 9.072 kg with a placeholder inertia; Sedan 1.889 kg)"),
    "lca": (2.72, (0.0708, 0.5112, -0.0984), (0.01602, 0.02066, 0.03462, 0.000541, -0.004128, -0.000217), "[S] mass and principal moments, rotated to C [D]"),
    # knuckle CoM: the table's (0, 0.6501, 0) is the rounded UPRIGHT point; UPRIGHT is used
    "knuckle": (13.51, F["UPRIGHT"], (0.0138, 0.0146, 0.00283, 0.0, 0.0, 0.0), "[S] E90 upright"),
    "strut": (13.5, (-0.0445, 0.5804, 0.2337), (0.2581, 0.2581, 0.0191, -0.0069, 0.0412, 0.0412), "[S] mass; slender-rod inertia L = 0.483 m [D]"),
    "tierod": (1.13, (-0.2, 0.3874, -0.0256), (0.01349, 0.000304, 0.01327, 0.0, 0.0, -0.00172), "[S] mass; rod L = 0.378 m [D]"),
    "uca": (4.744, (-2.7712, 0.4393, 0.0980), (0.02386, 0.02817, 0.00719, -0.00124, 0.00067, 0.00475), "[S] Sedan_MultiLink; rotated [D]"),
    "lateral": (1.910, (-2.7242, 0.3893, -0.1130), (0.05412, 0.000627, 0.05393, 0.000737, 0.000133, -0.00426), "[S] Sedan; rotated [D]"),
    "toe": (1.0, (-2.9577, 0.3903, -0.0860), (0.02482, 0.00143, 0.02558, -0.0051, -0.00056, -0.00271), "[A] mass (Chrono: massless distance link); rod L = 0.557 m [D]"),
    "radius": (15.204, (-2.4782, 0.4923, -0.1320), (0.5152, 0.1406, 0.5144, -0.1478, -0.0207, -0.0731), "[S] Sedan (heavy for a steel link)"),
    "carrier": (3.201, R["UPRIGHT"], (0.0250, 0.00653, 0.0284, 0.0, 0.0, 0.0), "[S] Sedan (light)"),
}
# wheels: about the wheel centre, wheel-frame axes (spin axis y); put on the wheel links
WHEEL_FRONT = (39.16, (1.264, 2.282, 1.264), "[S] E90 spindle 9.96 + rim 18.0 + TMsimple tyre 11.2 kg")
WHEEL_REAR = (27.70, (1.170, 2.078, 1.170), "[S] Sedan spindle 1.103 + E90 rim 15.4 + TMsimple tyre 11.2 kg")

CAMBER_FRONT = -2.0  # deg [S] (getCamberAngle); rear 0 [S]

# §6 force elements
K_FRONT = 29770.0  # N/m [S]
C_FRONT = 4352.486957  # N s/m [S] (4 352.5)
D_FRONT = 1.3  # s/m degressivity [S]
PRELOAD_FRONT = 3587.0  # N compression at design length [D]
STOP_TRAVEL = 0.05  # m, stops at design length +- 0.05 [S]
# Rear spring, damper and bar: the data derives k = 33 840 N/m, preload 5 908 N, c = 9 350 N s/m and
# k_eq = 57 690 N/m from the targets below and motion ratios 0.5954 / 0.6637 / 0.6206, which are those
# of a radius link that does not spin about its own line; the sourced universal joint at TL_C makes
# it spin, and the ratios are 0.6120 / 0.6738 / 0.6383 (rear_motion_ratios below). The same targets
# are met with the ratios of the mechanism modelled.
REAR_WHEEL_RATE = 11995.0  # N/m, E90 rear wheel rate k MR^2 [S] (37 130 x 0.5684^2)
REAR_CORNER_LOAD = 3518.0  # N, sprung rear corner load the spring preload carries at design [D] (3.3)
REAR_WHEEL_DAMPING = 4118.0  # N s/m, E90 rear wheel damping [S] (5 810.4 x 0.8419^2)
REAR_ARB_ROLL_STIFFNESS = 49900.0  # N m/rad, E90 rear bar [S] (k_t = 4 030 N m/rad, W = 0.30, ratio 0.705)
ARB_FRONT = 82370.0  # N/m equivalent [D] from k_t = 8 970 N m/rad, W = 0.33 m [S]

# §8 tyres
TIRE = {
    "front": dict(radius=0.3186, width=0.225, kz=310526.0, pn=3089.1, c1=87137.0, c2=157052.0, cslip=156000.0,
                  fym=3423.0, fxm=3805.0, ua_calpha=115000.0),
    "rear": dict(radius=0.31785, width=0.255, kz=357859.0, pn=3285.2, c1=84164.0, c2=153729.0, cslip=139000.0,
                 fym=3637.0, fxm=4031.0, ua_calpha=101500.0),
}
UA_RELAXATION = 0.6  # m, REL_LEN_LAT [D from PAC2002 PTY1] (8.3)
RIM_RADIUS = 0.2286
PACEJKA = dict(fz0=3928.5, pcy1=1.3507, pdy1=1.0489, pdy2=-0.18033, pey1=-0.00747, pey2=-0.00632, pky1=-21.92,
               pky2=2.0012)

SIDES = [("l", +1), ("r", -1)]


def side_point(p, s):
    return p if s > 0 else mirror(p)


def mirror_inertia(I, s):
    ixx, iyy, izz, ixy, ixz, iyz = I
    if s < 0:
        ixy, iyz = -ixy, -iyz
    return (ixx, iyy, izz, ixy, ixz, iyz)


# --------------------------------------------------------------------------------------------
# Checks on the data
# --------------------------------------------------------------------------------------------


def sym_eigenvalues(I):
    """Eigenvalues of a symmetric 3x3 (ixx, iyy, izz, ixy, ixz, iyz), ascending (trig method)."""
    a, b, c, d, e, f = I  # [[a d e], [d b f], [e f c]]
    p1 = d * d + e * e + f * f
    q = (a + b + c) / 3.0
    if p1 == 0.0:
        return sorted([a, b, c])
    p2 = (a - q) ** 2 + (b - q) ** 2 + (c - q) ** 2 + 2 * p1
    p = math.sqrt(p2 / 6.0)
    B = [[(a - q) / p, d / p, e / p], [d / p, (b - q) / p, f / p], [e / p, f / p, (c - q) / p]]
    detB = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
            + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]))
    r = max(-1.0, min(1.0, detB / 2.0))
    phi = math.acos(r) / 3.0
    l1 = q + 2 * p * math.cos(phi)
    l3 = q + 2 * p * math.cos(phi + 2 * math.pi / 3)
    l2 = 3 * q - l1 - l3
    return sorted([l1, l2, l3])


def check_inertias():
    notes = []
    for name, (m, com, I, _src) in BODIES.items():
        ev = sym_eigenvalues(I)
        if ev[0] <= 0 or ev[0] + ev[1] < ev[2] * (1 - 1e-12):
            raise SystemExit("inertia of %s is not physical: principal %s" % (name, ev))
        notes.append((name, ev))
    return notes


def orthogonalize(a, b):
    """b made exactly perpendicular to a (Gram-Schmidt), unit length."""
    a = unit(a)
    return unit(sub(b, mul(a, dot(a, b))))


# --------------------------------------------------------------------------------------------
# Derived quantities
# --------------------------------------------------------------------------------------------

def solve_linear(A, b):
    """x with A x = b (Gaussian elimination, partial pivoting)."""
    n = len(A)
    M = [list(A[i]) + [b[i]] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(n):
            if r != c:
                f = M[r][c] / M[c][c]
                M[r] = [M[r][k] - f * M[c][k] for k in range(n + 1)]
    return [M[i][n] / M[i][i] for i in range(n)]


def rear_motion_ratios(spin=True):
    """First-order kinematics of the left rear multilink at design (velocity analysis, §4.2 points).

    The carrier's twist (v at the origin, w) and the upper arm's rate about UA_F-UA_B satisfy: UA_U
    moves with the arm, the lateral, toe and radius links keep their lengths, and the wheel centre
    rises at 1 m/s. The radius link then turns about TL_C with the velocity of TL_U; with spin=True
    its angular velocity lies in the span of its universal joint's two axes, with spin=False it is
    the one perpendicular to the link line (a link free to turn about TL_C whose rotation about its
    own line is left out: the data's derivation). Returns the spring and damper shortening and the
    vertical motion of SPRING_L per wheel travel."""
    def rows(p):  # velocity of carrier point p = v + w x p: coefficients of (v, w) per component
        out = []
        for i in range(3):
            e = [0.0, 0.0, 0.0]
            e[i] = 1.0
            out.append(e + list(cross(p, e)))
        return out
    A, b = [], []
    arm = unit(sub(R["UA_B"], R["UA_F"]))
    g = cross(arm, sub(R["UA_U"], R["UA_F"]))
    for i, r in enumerate(rows(R["UA_U"])):
        A.append(r + [-g[i]])
        b.append(0.0)
    for c, u in (("LAT_C", "LAT_U"), ("TIEROD_C", "TIEROD_U"), ("TL_C", "TL_U")):
        d = sub(R[u], R[c])
        rr = rows(R[u])
        A.append([sum(d[i] * rr[i][k] for i in range(3)) for k in range(6)] + [0.0])
        b.append(0.0)
    A.append(rows(R["SPINDLE"])[2] + [0.0])
    b.append(1.0)
    x = solve_linear(A, b)
    r_u = sub(R["TL_U"], R["TL_C"])
    v_u = add(x[0:3], cross(x[3:6], R["TL_U"]))
    if spin:
        c1, c2 = cross(unit(TL_AXIS_CHASSIS), r_u), cross(TL_AXIS_LINK, r_u)
        ab = solve_linear([[dot(c1, c1), dot(c1, c2)], [dot(c2, c1), dot(c2, c2)]], [dot(c1, v_u), dot(c2, v_u)])
        w = add(mul(unit(TL_AXIS_CHASSIS), ab[0]), mul(TL_AXIS_LINK, ab[1]))
    else:
        w = mul(cross(r_u, v_u), 1.0 / dot(r_u, r_u))
    assert norm(sub(cross(w, r_u), v_u)) < 1e-12
    def shortening(c, l):
        return dot(unit(sub(R[c], R[l])), cross(w, sub(R[l], R["TL_C"])))
    return (shortening("SPRING_C", "SPRING_L"), shortening("SHOCK_C", "SHOCK_L"),
            cross(w, sub(R["SPRING_L"], R["TL_C"]))[2])


# The data's ratios are the no-spin ones (to the 4 digits it gives): the cause of the difference.
assert all(abs(a - b) < 0.5e-4 for a, b in zip(rear_motion_ratios(spin=False), (0.5954, 0.6637, 0.6206)))
MR_RSPRING, MR_RSHOCK, MR_RBAR = rear_motion_ratios()
REAR_TRACK = 2 * R["SPINDLE"][1]
K_REAR = REAR_WHEEL_RATE / MR_RSPRING**2  # N/m [D]
PRELOAD_REAR = REAR_CORNER_LOAD / MR_RSPRING  # N [D]
C_REAR = REAR_WHEEL_DAMPING / MR_RSHOCK**2  # N s/m [D]
ARB_REAR = REAR_ARB_ROLL_STIFFNESS / (MR_RBAR * REAR_TRACK)**2  # N/m equivalent [D]

L_STRUT = norm(sub(F["STRUT_C"], F["STRUT_U"]))  # front strut/spring/damper design length
L0_STRUT = L_STRUT + PRELOAD_FRONT / K_FRONT
L_RSPRING = norm(sub(R["SPRING_C"], R["SPRING_L"]))
L0_RSPRING = L_RSPRING + PRELOAD_REAR / K_REAR
L_RSHOCK = norm(sub(R["SHOCK_C"], R["SHOCK_L"]))
L_TIEROD = norm(sub(F["TIEROD_U"], F["TIEROD_C"]))


def link_universal_axes(p_inner, p_outer):
    """Universal at the chassis/rack end of a binary link: <axis> fixed in the predecessor,
    perpendicular to the link line (normalize(link x z), horizontal); <axis2> fixed in the link,
    link x axis, perpendicular to both."""
    l = unit(sub(p_outer, p_inner))
    a1 = unit(cross(l, (0.0, 0.0, 1.0)))
    a2 = unit(cross(l, a1))
    return a1, a2


LAT_AXIS_LINK_ORTHO = orthogonalize(LAT_AXIS_CHASSIS, LAT_AXIS_LINK)

# --------------------------------------------------------------------------------------------
# URDF writer
# --------------------------------------------------------------------------------------------

MATERIALS = [
    ("paint", (0.10, 0.30, 0.72, 1.0)),
    ("glass", (0.07, 0.09, 0.12, 1.0)),
    ("tyre", (0.05, 0.05, 0.055, 1.0)),
    ("rim", (0.78, 0.80, 0.83, 1.0)),
    ("steel", (0.56, 0.58, 0.61, 1.0)),
    ("cast", (0.36, 0.37, 0.39, 1.0)),
    ("strut_red", (0.80, 0.12, 0.10, 1.0)),
    ("spring_yellow", (0.95, 0.78, 0.10, 1.0)),
]


def rpy_z_to(d):
    """rpy turning the local z axis onto direction d (roll 0)."""
    yaw = math.atan2(d[1], d[0])
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    if math.hypot(d[0], d[1]) < 1e-12:
        yaw = 0.0
    return (0.0, pitch, yaw)


def cyl(p, q, r, mat):
    d = sub(q, p)
    return ('    <visual><origin xyz="%s" rpy="%s"/><geometry><cylinder radius="%s" length="%s"/></geometry>'
            '<material name="%s"/></visual>' % (v6(mid(p, q)), v6(rpy_z_to(d)), fmt6(r), fmt6(norm(d)), mat))


def box(c, size, mat, rpy=(0.0, 0.0, 0.0)):
    return ('    <visual><origin xyz="%s" rpy="%s"/><geometry><box size="%s"/></geometry><material name="%s"/></visual>'
            % (v6(c), v6(rpy), v6(size), mat))


def mesh_visual(filename, mat, xyz=(0.0, 0.0, 0.0)):
    return ('    <visual><origin xyz="%s" rpy="0 0 0"/><geometry><mesh filename="meshes/%s"/></geometry>'
            '<material name="%s"/></visual>' % (v3(xyz), filename, mat))


def inertial(m, com, I):
    ixx, iyy, izz, ixy, ixz, iyz = I
    return ('    <inertial><origin xyz="%s" rpy="0 0 0"/><mass value="%s"/>\n'
            '      <inertia ixx="%s" ixy="%s" ixz="%s" iyy="%s" iyz="%s" izz="%s"/></inertial>'
            % (v3(com), fmt(m), fmt(ixx), fmt(ixy), fmt(ixz), fmt(iyy), fmt(iyz), fmt(izz)))


def link(name, body_key, s, visuals, comment=None):
    m, com, I, src = BODIES[body_key]
    out = []
    if comment:
        out.append("  <!-- %s -->" % comment)
    out.append('  <link name="%s">  <!-- %s -->' % (name, src))
    out.append(inertial(m, side_point(com, s), mirror_inertia(I, s)))
    out.extend(visuals)
    out.append("  </link>")
    return "\n".join(out)


def floating_child(name, child):
    return ('  <joint name="%s_free" type="floating"><parent link="chassis"/><child link="%s"/>'
            '<origin xyz="0 0 0" rpy="0 0 0"/></joint>' % (name, child))


def loop(name, typ, pred, succ, point, axis=None, axis2=None, succ_point=None, length=None):
    sp = point if succ_point is None else succ_point
    out = ['  <loop name="%s" type="%s">' % (name, typ),
           '    <predecessor link="%s"><origin xyz="%s" rpy="0 0 0"/></predecessor>' % (pred, v3(point)),
           '    <successor link="%s"><origin xyz="%s" rpy="0 0 0"/></successor>' % (succ, v3(sp))]
    if axis is not None:
        out.append('    <axis xyz="%s"/>' % v3(axis))
    if axis2 is not None:
        out.append('    <axis2 xyz="%s"/>' % v3(axis2))
    if length is not None:
        out.append('    <length value="%s"/>' % fmt(length))
    out.append("  </loop>")
    return "\n".join(out)


ROWS = {"revolute": 5, "prismatic": 5, "spherical": 3, "universal": 4, "distance": 1}


class Counter:
    def __init__(self):
        self.n = {}

    def add(self, typ):
        self.n[typ] = self.n.get(typ, 0) + 1

    def rows(self):
        return sum(ROWS[t] * c for t, c in self.n.items())


def build_urdf(variant):
    """variant 20: tie rods as bodies; 18: front tie rods as distance loops; 22: the 18-body model with
    the four wheels as bodies on revolute spin joints (spinning wheels)."""
    assert variant in (18, 20, 22)
    spin = variant == 22
    cnt = Counter()
    cnt.add("prismatic")  # the rack tree joint
    links, joints, loops, forces = [], [], [], []
    bodies = ["chassis", "rack"]

    # --- world and chassis
    links.append('  <link name="world"/>  <!-- road frame: plane z = 0, x forward, y left, z up (ISO 8855) -->')
    links.append("\n".join([
        "  <!-- Chassis frame = C. Ixz = 0 [A]: the sourced product of inertia 42 kg m^2 sits in Chrono's Iyz",
        "       slot and was probably meant as Ixz (vehicle-data.md section 9.3; section 2 allows Ixz = 0...42).",
        "       A chassis symmetric about its centre plane has Ixy = Iyz = 0, so Iyz is 0 too; with the value's",
        "       meaning unknown, 0 keeps the roll and yaw axes uncoupled rather than guess a sign. -->",
        '  <link name="chassis">  <!-- %s -->' % BODIES["chassis"][3],
        inertial(*BODIES["chassis"][:3]),
        mesh_visual("chassis.obj", "paint"),
        mesh_visual("chassis_glass.obj", "glass"),
        # steering-rack housing and the front/rear subframe cross members (decor on the chassis)
        cyl((-0.2, -0.16, -0.05), (-0.2, 0.16, -0.05), 0.028, "cast"),
        box((-0.05, 0.0, -0.10), (0.10, 0.70, 0.06), "cast"),
        box((-2.75, 0.0, -0.06), (0.10, 0.30, 0.08), "cast"),
        "  </link>"]))
    joints.append('  <!-- The world is the road; the chassis frame C sits 0.305 m above it (ground at z = -0.305 in C). -->\n'
                  '  <joint name="chassis_free" type="floating"><parent link="world"/><child link="chassis"/>'
                  '<origin xyz="0 0 0.305" rpy="0 0 0"/></joint>')

    # --- steering rack
    links.append(link("rack", "rack", +1, [cyl((-0.2, -0.2, -0.05), (-0.2, 0.2, -0.05), 0.013, "steel")],
                      comment="Steering rack; TIEROD_C (-0.2, +-0.2, -0.05) rides on it"))
    joints.append('  <!-- Rack: the only tree joint with rows (5); +y moves the rack left and yaws both wheels right (vehicle-data.md 7). -->\n'
                  '  <joint name="steering_rack" type="prismatic"><parent link="chassis"/><child link="rack"/>'
                  '<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>'
                  '<limit lower="-0.12" upper="0.12" effort="10000" velocity="1"/></joint>')
    joints.append('  <!-- The rack is position-driven: one rheonomic row q(steering_rack) = f(t). A scene\'s steering effect\n'
                  '       gives f (handwheel angle / ratio / linkage gain); without it the rack is held at zero. -->\n'
                  '  <driver name="steering" joint="steering_rack"/>')

    camber = math.radians(CAMBER_FRONT)

    # --- front McPherson, both sides
    for side, s in SIDES:
        P = {k: side_point(v, s) for k, v in F.items()}
        pre = "f" + side
        lca, knu, whl, strut, tie = pre + "_lca", pre + "_knuckle", pre + "_wheel", pre + "_strut", pre + "_tierod"
        u_dn = unit(sub(P["STRUT_U"], P["STRUT_C"]))  # strut line, top -> bottom
        lca_axis = unit(sub(P["LCA_B"], P["LCA_F"]))
        bodies += [lca, knu, strut] + ([tie] if variant == 20 else []) + ([whl] if spin else [])

        links.append(link(lca, "lca", s, [
            cyl(P["LCA_F"], P["LCA_U"], 0.016, "steel"),
            cyl(P["LCA_B"], P["LCA_U"], 0.016, "steel"),
            cyl(sub(P["LCA_F"], mul(lca_axis, 0.025)), add(P["LCA_F"], mul(lca_axis, 0.025)), 0.025, "cast"),
            cyl(sub(P["LCA_B"], mul(lca_axis, 0.025)), add(P["LCA_B"], mul(lca_axis, 0.025)), 0.028, "cast"),
        ], comment="%s front %s side" % (pre, "left" if s > 0 else "right")))
        stub = (0.0, s * 0.64, 0.0), (0.0, s * 0.70, 0.0)
        links.append(link(knu, "knuckle", s, [
            cyl(P["LCA_U"], P["STRUT_U"], 0.028, "cast"),
            box(P["UPRIGHT"], (0.11, 0.05, 0.13), "cast"),
            cyl(stub[0], stub[1], 0.045, "cast"),
            cyl(P["UPRIGHT"], P["TIEROD_U"], 0.014, "cast"),
            cyl(P["STRUT_U"], sub(P["STRUT_U"], mul(u_dn, 0.27)), 0.032, "strut_red"),  # damper tube
        ]))
        links.append(link(strut, "strut", s, [
            cyl(P["STRUT_C"], add(P["STRUT_C"], mul(u_dn, 0.26)), 0.011, "steel"),  # piston rod
            cyl(sub(P["STRUT_C"], mul(u_dn, 0.01)), add(P["STRUT_C"], mul(u_dn, 0.025)), 0.06, "cast"),  # top mount
            cyl(add(P["STRUT_C"], mul(u_dn, 0.03)), add(P["STRUT_C"], mul(u_dn, 0.20)), 0.065, "spring_yellow"),
        ]))
        # wheel link welded to the knuckle at SPINDLE, rotated by the camber about C-x.
        roll = -camber if s > 0 else camber
        mw, Iw, srcw = WHEEL_FRONT
        links.append("\n".join([
            '  <link name="%s">  <!-- %s -->' % (whl, srcw),
            inertial(mw, (0.0, 0.0, 0.0), (Iw[0], Iw[1], Iw[2], 0.0, 0.0, 0.0)),
            mesh_visual("wheel_front_tyre.obj", "tyre"),
            mesh_visual("wheel_front_rim.obj", "rim"),
            "  </link>"]))
        if variant == 20:
            links.append(link(tie, "tierod", s, [cyl(P["TIEROD_C"], P["TIEROD_U"], 0.011, "steel")]))

        joints.append(floating_child(lca, lca))
        joints.append(floating_child(knu, knu))
        joints.append(floating_child(strut, strut))
        if variant == 20:
            joints.append(floating_child(tie, tie))
        cmt = ("  <!-- Camber -2 deg (top of the wheel leaning inward). The spin axis pointing outward is then\n"
               "       (0, cos 2deg, sin 2deg) on the left: outward AND up, i.e. Rx(+2deg) applied to y, so roll = +0.0349066.\n"
               "       On the right the mirrored spin line is (0, -cos, sin); the wheel frame is kept right-handed with x\n"
               "       forward, so its y axis is the same line pointing inward, (0, cos, -sin) = Rx(-2deg) y: roll = -0.0349066.\n"
               "       Every wheel frame thus has x forward and y ~ +y_C; the wheel meshes are symmetric about their x-z plane. -->")
        if spin:
            joints.append(("%s\n  <!-- Spinning wheels: a revolute spin joint about the wheel frame's y (the spin axis, pointing\n"
                           "       left on both sides), q > 0 rolling forward. -->\n" % cmt if s > 0 else "") +
                          '  <joint name="%s_spin" type="continuous"><parent link="%s"/><child link="%s"/>'
                          '<origin xyz="%s" rpy="%s 0 0"/><axis xyz="0 1 0"/></joint>' % (whl, knu, whl, v3(P["SPINDLE"]), fmt(roll)))
            cnt.add("revolute")
        else:
            joints.append(("%s\n" % cmt if s > 0 else "") +
                          '  <joint name="%s_weld" type="fixed"><parent link="%s"/><child link="%s"/>'
                          '<origin xyz="%s" rpy="%s 0 0"/></joint>' % (whl, knu, whl, v3(P["SPINDLE"]), fmt(roll)))

        # loops
        loops.append("  <!-- %s: LCA revolute about LCA_F->LCA_B at their midpoint; ball at LCA_U -->" % pre)
        loops.append(loop(pre + "_lca_pivot", "revolute", "chassis", lca, mid(P["LCA_F"], P["LCA_B"]), axis=lca_axis))
        cnt.add("revolute")
        loops.append(loop(pre + "_lca_ball", "spherical", lca, knu, P["LCA_U"]))
        cnt.add("spherical")
        loops.append("  <!-- %s: strut top spherical at STRUT_C; strut-knuckle translational along STRUT_C->STRUT_U\n"
                     "       (positive = extension); the strut turns with the knuckle when steering -->" % pre)
        loops.append(loop(pre + "_strut_top", "spherical", "chassis", strut, P["STRUT_C"]))
        cnt.add("spherical")
        loops.append(loop(pre + "_strut_slide", "prismatic", strut, knu, P["STRUT_U"], axis=u_dn))
        cnt.add("prismatic")
        if variant == 20:
            a1, a2 = link_universal_axes(P["TIEROD_C"], P["TIEROD_U"])
            assert abs(dot(a1, a2)) < 1e-12
            loops.append("  <!-- %s: tie rod universal at TIEROD_C (axis in the rack, perpendicular to the rod and horizontal;\n"
                         "       axis2 in the rod = rod x axis) + spherical at TIEROD_U -->" % pre)
            loops.append(loop(pre + "_tierod_inner", "universal", "rack", tie, P["TIEROD_C"], axis=a1, axis2=a2))
            cnt.add("universal")
            loops.append(loop(pre + "_tierod_outer", "spherical", tie, knu, P["TIEROD_U"]))
            cnt.add("spherical")
        else:
            loops.append("  <!-- %s: massless tie rod, distance |TIEROD_U - TIEROD_C| = %.6f m between rack and knuckle -->"
                         % (pre, L_TIEROD))
            loops.append(loop(pre + "_tierod", "distance", "rack", knu, P["TIEROD_C"], succ_point=P["TIEROD_U"],
                              length=L_TIEROD))
            cnt.add("distance")

        # force elements
        forces.append("  <!-- %s strut: coaxial spring + degressive damper STRUT_C-STRUT_U; design length %.6f m,\n"
                      "       preload 3587 N compression there [D] -> free length %.6f + %.6f = %.6f m; k, c, d [S] -->"
                      % (pre, L_STRUT, L_STRUT, PRELOAD_FRONT / K_FRONT, L0_STRUT))
        forces.append('  <spring_damper name="%s_strut" stiffness="%s" damping="%s" damping_degressivity="%s" free_length="%s">\n'
                      '    <predecessor link="chassis"><origin xyz="%s"/></predecessor>\n'
                      '    <successor link="%s"><origin xyz="%s"/></successor>\n'
                      '  </spring_damper>'
                      % (pre, fmt(K_FRONT), fmt(round(C_FRONT, 1)), fmt(D_FRONT), fmt(L0_STRUT), v3(P["STRUT_C"]), knu,
                         v3(P["STRUT_U"])))
        forces.append("  <!-- %s bump/rebound stops: linear, stiffness 2k, at design length %.6f -+ 0.05 m [S] -->"
                      % (pre, L_STRUT))
        forces.append('  <bump_stop name="%s_bump" stiffness="%s" min_length="%s" max_length="%s">\n'
                      '    <predecessor link="chassis"><origin xyz="%s"/></predecessor>\n'
                      '    <successor link="%s"><origin xyz="%s"/></successor>\n'
                      '  </bump_stop>'
                      % (pre, fmt(2 * K_FRONT), fmt(L_STRUT - STOP_TRAVEL), fmt(L_STRUT + STOP_TRAVEL), v3(P["STRUT_C"]),
                         knu, v3(P["STRUT_U"])))

    # --- rear multilink, both sides
    for side, s in SIDES:
        P = {k: side_point(v, s) for k, v in R.items()}
        pre = "r" + side
        uca, lat, toe, rad, car, whl = (pre + "_uca", pre + "_lateral", pre + "_toe", pre + "_radius", pre + "_carrier",
                                        pre + "_wheel")
        bodies += [uca, lat, toe, rad, car] + ([whl] if spin else [])
        uca_axis = unit(sub(P["UA_B"], P["UA_F"]))
        tl = sub(P["TL_U"], P["TL_C"])
        t_seat = dot(sub(P["SPRING_L"], P["TL_C"]), tl) / dot(tl, tl)
        seat_base = lerp3(P["TL_C"], P["TL_U"], t_seat)
        u_spring = unit(sub(P["SPRING_C"], P["SPRING_L"]))

        links.append(link(uca, "uca", s, [
            cyl(P["UA_F"], P["UA_U"], 0.015, "steel"),
            cyl(P["UA_B"], P["UA_U"], 0.015, "steel"),
            cyl(sub(P["UA_F"], mul(uca_axis, 0.025)), add(P["UA_F"], mul(uca_axis, 0.025)), 0.024, "cast"),
            cyl(sub(P["UA_B"], mul(uca_axis, 0.025)), add(P["UA_B"], mul(uca_axis, 0.025)), 0.024, "cast"),
        ], comment="%s rear %s side" % (pre, "left" if s > 0 else "right")))
        links.append(link(lat, "lateral", s, [cyl(P["LAT_C"], P["LAT_U"], 0.014, "steel")]))
        links.append(link(toe, "toe", s, [cyl(P["TIEROD_C"], P["TIEROD_U"], 0.011, "steel")]))
        links.append(link(rad, "radius", s, [
            cyl(P["TL_C"], P["TL_U"], 0.022, "steel"),
            cyl(seat_base, P["SPRING_L"], 0.025, "steel"),
            cyl(P["SPRING_L"], add(P["SPRING_L"], mul(u_spring, 0.012)), 0.06, "cast"),  # spring seat
            cyl(P["SPRING_L"], add(P["SPRING_L"], mul(u_spring, 0.16)), 0.05, "spring_yellow"),  # spring (lower part)
            cyl(P["SHOCK_L"], add(P["SHOCK_L"], mul(unit(sub(P["SHOCK_C"], P["SHOCK_L"])), 0.25)), 0.025, "strut_red"),
        ]))
        x0 = P["SPINDLE"][0]
        links.append(link(car, "carrier", s, [
            cyl(P["LAT_U"], P["UA_U"], 0.025, "cast"),
            box(P["UPRIGHT"], (0.12, 0.05, 0.14), "cast"),
            cyl((x0, s * 0.69, 0.0), (x0, s * 0.74, 0.0), 0.045, "cast"),
            cyl(P["UPRIGHT"], P["TIEROD_U"], 0.015, "cast"),
            cyl(P["UPRIGHT"], P["TL_U"], 0.02, "cast"),
        ]))
        mw, Iw, srcw = WHEEL_REAR
        links.append("\n".join([
            '  <link name="%s">  <!-- %s -->' % (whl, srcw),
            inertial(mw, (0.0, 0.0, 0.0), (Iw[0], Iw[1], Iw[2], 0.0, 0.0, 0.0)),
            mesh_visual("wheel_rear_tyre.obj", "tyre"),
            mesh_visual("wheel_rear_rim.obj", "rim"),
            "  </link>"]))
        for b in (uca, lat, toe, rad, car):
            joints.append(floating_child(b, b))
        if spin:
            joints.append(("  <!-- Rear camber and toe 0 [S]: the wheel frame is C-parallel at SPINDLE; spin about its y. -->\n"
                           if s > 0 else "") +
                          '  <joint name="%s_spin" type="continuous"><parent link="%s"/><child link="%s"/>'
                          '<origin xyz="%s" rpy="0 0 0"/><axis xyz="0 1 0"/></joint>' % (whl, car, whl, v3(P["SPINDLE"])))
            cnt.add("revolute")
        else:
            joints.append(("  <!-- Rear camber and toe 0 [S]: the wheel frame is C-parallel at SPINDLE. -->\n" if s > 0 else "") +
                          '  <joint name="%s_weld" type="fixed"><parent link="%s"/><child link="%s"/>'
                          '<origin xyz="%s" rpy="0 0 0"/></joint>' % (whl, car, whl, v3(P["SPINDLE"])))

        loops.append("  <!-- %s: upper A-arm revolute about UA_F->UA_B at their midpoint; ball at UA_U -->" % pre)
        loops.append(loop(pre + "_uca_pivot", "revolute", "chassis", uca, mid(P["UA_F"], P["UA_B"]), axis=uca_axis))
        cnt.add("revolute")
        loops.append(loop(pre + "_uca_ball", "spherical", uca, car, P["UA_U"]))
        cnt.add("spherical")
        la1 = side_point(LAT_AXIS_CHASSIS, s)
        la2 = side_point(LAT_AXIS_LINK_ORTHO, s)
        assert abs(dot(la1, la2)) < 1e-12
        loops.append("  <!-- %s: lateral link universal at LAT_C, axes [S] (axis: chassis side, axis2: link side, made exactly\n"
                     "       perpendicular to axis: the sourced pair has a dot product of %.1e) + spherical at LAT_U -->"
                     % (pre, dot(LAT_AXIS_CHASSIS, LAT_AXIS_LINK)))
        loops.append(loop(pre + "_lateral_inner", "universal", "chassis", lat, P["LAT_C"], axis=la1, axis2=la2))
        cnt.add("universal")
        loops.append(loop(pre + "_lateral_outer", "spherical", lat, car, P["LAT_U"]))
        cnt.add("spherical")
        ta1, ta2 = link_universal_axes(P["TIEROD_C"], P["TIEROD_U"])
        assert abs(dot(ta1, ta2)) < 1e-12
        loops.append("  <!-- %s: toe link universal at TIEROD_C (axis in the chassis: normalize(link x z); axis2 in the link:\n"
                     "       link x axis) + spherical at TIEROD_U -->" % pre)
        loops.append(loop(pre + "_toe_inner", "universal", "chassis", toe, P["TIEROD_C"], axis=ta1, axis2=ta2))
        cnt.add("universal")
        loops.append(loop(pre + "_toe_outer", "spherical", toe, car, P["TIEROD_U"]))
        cnt.add("spherical")
        ra1 = unit(side_point(TL_AXIS_CHASSIS, s))
        ra2 = side_point(TL_AXIS_LINK, s)
        assert abs(dot(ra1, ra2)) < 1e-12
        loops.append("  <!-- %s: radius link universal at TL_C, axes [S] (chassis (0.272, 0.962, 0) normalized, link (0, 0, 1))\n"
                     "       + spherical at TL_U -->" % pre)
        loops.append(loop(pre + "_radius_inner", "universal", "chassis", rad, P["TL_C"], axis=ra1, axis2=ra2))
        cnt.add("universal")
        loops.append(loop(pre + "_radius_outer", "spherical", rad, car, P["TL_U"]))
        cnt.add("spherical")

        forces.append("  <!-- %s spring SPRING_C (chassis) - SPRING_L (radius link), motion ratio %.4f (universal at TL_C) [D]:\n"
                      "       k = 11 995 N/m wheel rate / MR^2 = %.1f N/m, preload 3 518 N corner load / MR = %.1f N at the design\n"
                      "       length %.6f m -> free length %.6f + %.6f = %.6f m [D] -->"
                      % (pre, MR_RSPRING, K_REAR, PRELOAD_REAR, L_RSPRING, L_RSPRING, PRELOAD_REAR / K_REAR, L0_RSPRING))
        forces.append('  <spring_damper name="%s_spring" stiffness="%s" damping="0" free_length="%s">\n'
                      '    <predecessor link="chassis"><origin xyz="%s"/></predecessor>\n'
                      '    <successor link="%s"><origin xyz="%s"/></successor>\n'
                      '  </spring_damper>' % (pre, fmt(K_REAR), fmt(L0_RSPRING), v3(P["SPRING_C"]), rad, v3(P["SPRING_L"])))
        forces.append("  <!-- %s damper SHOCK_C - SHOCK_L (radius link), motion ratio %.4f: linear c = 4 118 N s/m wheel damping\n"
                      "       / MR^2 = %.1f N s/m [D]; design length %.6f m (stiffness 0, so free_length is only recorded) -->"
                      % (pre, MR_RSHOCK, C_REAR, L_RSHOCK))
        forces.append('  <spring_damper name="%s_damper" stiffness="0" damping="%s" free_length="%s">\n'
                      '    <predecessor link="chassis"><origin xyz="%s"/></predecessor>\n'
                      '    <successor link="%s"><origin xyz="%s"/></successor>\n'
                      '  </spring_damper>' % (pre, fmt(C_REAR), fmt(L_RSHOCK), v3(R_side(s, "SHOCK_C")), rad,
                                              v3(R_side(s, "SHOCK_L"))))

    # --- anti-roll bars
    forces.append("  <!-- Anti-roll bars as vertical force pairs F = k_eq (dz_L - dz_R) along the chassis z, reaction on the\n"
                  "       chassis. Front: k_t = 8 970 N m/rad, W = 0.33 m [S] -> k_eq = k_t / W^2 = 82 370 N/m [D], at the\n"
                  "       ARB droplink points on the LCAs [D]. Rear: 49 900 N m/rad [S] / (MR %.4f x track %.4f m)^2 = %.0f N/m at\n"
                  "       SPRING_L on the radius links [D]. -->" % (MR_RBAR, REAR_TRACK, ARB_REAR))
    forces.append('  <antiroll_bar name="front_arb" stiffness="%s">\n'
                  '    <frame link="chassis"/>\n'
                  '    <left link="fl_lca"><origin xyz="%s"/></left>\n'
                  '    <right link="fr_lca"><origin xyz="%s"/></right>\n'
                  '  </antiroll_bar>' % (fmt(ARB_FRONT), v3(F["ARB"]), v3(mirror(F["ARB"]))))
    forces.append('  <antiroll_bar name="rear_arb" stiffness="%s">\n'
                  '    <frame link="chassis"/>\n'
                  '    <left link="rl_radius"><origin xyz="%s"/></left>\n'
                  '    <right link="rr_radius"><origin xyz="%s"/></right>\n'
                  '  </antiroll_bar>' % (fmt(ARB_REAR), v3(R["SPRING_L"]), v3(mirror(R["SPRING_L"]))))

    # --- tyres
    forces.append("  <!-- Tyres (vehicle-data.md 8), on the wheel links (origin = wheel centre, axis = spin axis y):\n"
                  "       radius, width, vertical stiffness, rolling resistance [S] E90 TMeasy; vertical damping 1000 N s/m [A]\n"
                  "       (8 allows 1000-3000; TMeasy has 186.5/191.3); cornering: TMeasy dfy0 at pn / 2pn with the quadratic\n"
                  "       load rule [S]; bilinear mu 1.1 = TMeasy fym/pn = 1.108 (front) / 1.107 (rear) [D]; Fiala umax/umin\n"
                  "       1.0/0.8 [A], cslip = TMeasy dfx0 at the static load [D]; Pacejka PAC2002 pure lateral of the Chrono\n"
                  "       Sedan 245/40 R18 (fz0 = FNOMIN*LFZO) [S], one set for both axles [A]; UA: the set of 8.3 [D/A]\n"
                  "       (CALPHA, CSLIP, UMAX/UMIN, REL_LEN_LAT as relaxation_length)." +
                  ("\n       Spinning wheels: <longitudinal> F_x = stiffness * kappa up to mu * F_z for the pure-lateral laws;\n"
                   "       stiffness = TMeasy dfx0 at the static load [D], mu = TMeasy fxm/pn = 1.232 / 1.227 [D]." if spin else "") +
                  " -->")
    for name, whl, key in (("fl", "fl_wheel", "front"), ("fr", "fr_wheel", "front"), ("rl", "rl_wheel", "rear"),
                           ("rr", "rr_wheel", "rear")):
        t = TIRE[key]
        forces.append("\n".join([
            '  <tire name="%s" link="%s" radius="%s" width="%s">' % (name, whl, fmt(t["radius"]), fmt(t["width"])),
            '    <origin xyz="0 0 0"/>',
            '    <axis xyz="0 1 0"/>',
            '    <vertical stiffness="%s" damping="1000"/>' % fmt(t["kz"]),
            '    <rolling_resistance coefficient="0.01"/>',
            '    <cornering nominal_load="%s" c1="%s" c2="%s"/>' % (fmt(t["pn"]), fmt(t["c1"]), fmt(t["c2"])),
            '    <bilinear mu="1.1"/>',
            '    <fiala umax="1.0" umin="0.8" cslip="%s"/>' % fmt(t["cslip"]),
            '    <pacejka %s/>' % " ".join('%s="%s"' % (k, fmt(v)) for k, v in PACEJKA.items()),
            '    <ua calpha="%s" cslip="%s" umax="1.0" umin="0.8" relaxation_length="%s"/>'
            % (fmt(t["ua_calpha"]), fmt(t["cslip"]), fmt(UA_RELAXATION)),
        ] + (['    <longitudinal stiffness="%s" mu="%s"/>' % (fmt(t["cslip"]), fmt(round(t["fxm"] / t["pn"], 2)))]
             if spin else []) + [
            '  </tire>']))

    # --- counts
    assert len(bodies) == variant, (len(bodies), bodies)
    ngc = 6 * len(bodies)
    rows = cnt.rows() + 1  # + the steering driver row
    expected = {20: 110, 18: 98, 22: 118}[variant]
    assert rows == expected, (rows, cnt.n)

    order = ["prismatic", "revolute", "spherical", "universal", "distance"]
    tally = ", ".join("%s %d x %d" % (t, cnt.n[t], ROWS[t]) for t in order if t in cnt.n)
    if spin:
        variant_text = ("22 bodies: vehicle_18.urdf (massless front tie rods) with the four wheels as bodies on revolute\n"
                        "     spin joints (continuous, about the wheel frame's y) at SPINDLE: spinning wheels, 4 x 5 more rows.")
    elif variant == 20:
        variant_text = ("20 bodies: chassis, steering rack; per front side LCA, knuckle (+ wheel, welded), strut, tie rod;\n"
                        "     per rear side upper A-arm, lateral link, toe link, radius link, carrier (+ wheel, welded).")
    else:
        variant_text = ("18 bodies: as vehicle.urdf but the two front tie rods are massless distance loops between the\n"
                        "     rack (TIEROD_C) and the knuckle (TIEROD_U), length %.6f m. With the steering driver row\n"
                        "     this is the paper's Table 1 count, 97 + 1 = 98 constraints." % L_TIEROD)
    tally += ", driver 1 x 1"
    header = "\n".join([
        '<?xml version="1.0"?>',
        "<!-- GENERATED by models/vehicle/generate.py - do not edit by hand; edit the script and rerun it.",
        "",
        "     Full vehicle for the J-turn: BMW E90 MacPherson front and chassis, Chrono \"Sedan\" multilink rear",
        "     shifted to the E90 rear track. Data: vehicle-data.md (../shared/vehicle/), taken from Project Chrono",
        "     (github.com/projectchrono/chrono, BSD-3-Clause) with derived [D] and assumed [A] values as tagged there",
        "     and in the comments below.",
        "",
        "     Frames: link 'world' is the road (plane z = 0; x forward, y left, z up, ISO 8855). The chassis frame C",
        "     (origin at the front-axle wheel-centre point at design ride height, axes as the road) is 0.305 m above",
        "     it. Every other link's frame coincides with C at the design pose (floating joints with identity origin,",
        "     the rack a prismatic joint), so inertial origins, visuals and loop origins are written in C",
        "     coordinates; the wheel links are %s knuckle/carrier at SPINDLE (wheel frame, spin axis y)."
        % ("joined by revolute spin joints to" if spin else "welded to"),
        "     Right side = left side mirrored (y -> -y; Ixy, Iyz change sign).",
        "",
        "     %s" % variant_text,
        "     Constraint rows: %s = %d; ngc = %d; DOF = %d (the rack driven)."
        % (tally, rows, ngc, ngc - rows),
        "     Force elements: strut spring-dampers and bump stops (front), springs and dampers (rear), anti-roll",
        "     bars, four tyres. -->",
        '<robot name="%s">' % {20: "vehicle", 18: "vehicle_18", 22: "vehicle_spin"}[variant],
    ])
    mats = "\n".join('  <material name="%s"><color rgba="%s"/></material>' % (n, " ".join(fmt(c) for c in rgba))
                     for n, rgba in MATERIALS)
    text = "\n\n".join([header, mats, "\n".join(links), "\n".join(joints),
                        "  <!-- Loop closures: both loop frames at the same C point (all link frames are C at design), axes as C\n"
                        "       directions (rpy 0). <axis> of a universal is fixed in the predecessor, <axis2> in the successor. -->\n"
                        + "\n".join(loops),
                        "\n".join(forces)]) + "\n</robot>\n"
    return text, cnt, ngc, rows


def R_side(s, key):
    return side_point(R[key], s)


# --------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------


class Mesh:
    def __init__(self):
        self.v = []
        self.f = []  # tuples of vertex indices (0-based), counter-clockwise seen from outside

    def vert(self, p):
        self.v.append(p)
        return len(self.v) - 1

    def face(self, *idx):
        self.f.append(tuple(idx))

    def extend(self, other):
        off = len(self.v)
        self.v.extend(other.v)
        self.f.extend(tuple(i + off for i in fc) for fc in other.f)

    def normals(self):
        acc = [(0.0, 0.0, 0.0)] * len(self.v)
        for fc in self.f:
            p0 = self.v[fc[0]]
            n = (0.0, 0.0, 0.0)
            for k in range(1, len(fc) - 1):
                n = add(n, cross(sub(self.v[fc[k]], p0), sub(self.v[fc[k + 1]], p0)))
            for i in fc:
                acc[i] = add(acc[i], n)
        out = []
        for n in acc:
            l = norm(n)
            out.append((0.0, 0.0, 1.0) if l == 0 else mul(n, 1.0 / l))
        return out


def write_obj(path, groups, header, mtllib=None):
    """groups: list of (name, material or None, Mesh)."""
    lines = ["# " + h for h in header]
    if mtllib:
        lines.append("mtllib " + mtllib)
    base = 1
    for name, mat, m in groups:
        ns = m.normals()
        lines.append("o " + name)
        for p in m.v:
            lines.append("v %s %s %s" % tuple(fmt(round(c, 4) + 0.0) for c in p))
        for n in ns:
            lines.append("vn %s %s %s" % tuple(fmt(round(c, 3) + 0.0) for c in n))
        if mat:
            lines.append("usemtl " + mat)
        lines.append("s 1")
        for fc in m.f:
            lines.append("f " + " ".join("%d//%d" % (i + base, i + base) for i in fc))
        base += len(m.v)
    data = "\n".join(lines) + "\n"
    with open(path, "w", newline="\n") as fh:
        fh.write(data)
    return len(data.encode())


def pl(x, table):
    """Piecewise-linear interpolation; table sorted by ascending x; clamped outside."""
    if x <= table[0][0]:
        return table[0][1]
    for (x0, y0), (x1, y1) in zip(table, table[1:]):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return table[-1][1]


# Body shell: stations along x (front to rear), each a cross-section from the left bottom edge over the
# roof to the right bottom edge; open bottom; end caps. Heights as height above the road (h), z = h + GROUND_Z.
X_FRONT, X_REAR = 0.79, -3.73  # length 4.52 m (front overhang 0.79, rear 0.97)
HALF_WIDTH = 0.90  # width 1.80 m
ARCH_R = 0.40  # wheel-arch radius about the wheel centre (tyre 0.32 + 0.08 clearance)
WHEEL_X = (0.0, R["SPINDLE"][0])

DECK = [(-3.73, 0.99), (-3.55, 1.03), (-2.95, 1.01), (-2.60, 0.99), (-0.50, 0.94), (0.0, 0.87),
        (0.40, 0.81), (0.79, 0.71)]  # hood, belt, trunk-lid top (h)
CABIN = [(-3.80, 0.0), (-3.20, 0.80), (-2.97, 1.02), (-2.35, 1.40), (-1.40, 1.41), (-0.50, 0.94), (-0.20, 0.70), (0.80, 0.0)]  # greenhouse (h)
BOTTOM = [(-3.73, 0.26), (-3.55, 0.22), (-3.35, 0.18), (0.45, 0.18), (0.79, 0.22)]  # sill/bumpers (h)
ROOF_H = 1.41


def hull_half_width(x):
    w = HALF_WIDTH
    if x > 0.25:
        w -= 0.20 * ((x - 0.25) / (X_FRONT - 0.25)) ** 2.5
    if x < -3.25:
        w -= 0.12 * ((-3.25 - x) / (-3.25 - X_REAR)) ** 2.5
    return w


NOSE_R, TAIL_R = 0.18, 0.12  # rounding radii of the front and rear ends (side and plan view)


def end_inset(x):
    """Inset of the section towards its middle near the ends: a quarter circle of radius NOSE_R/TAIL_R."""
    for x_end, r, sgn in ((X_FRONT, NOSE_R, 1.0), (X_REAR, TAIL_R, -1.0)):
        t = (x - (x_end - sgn * r)) / r * sgn
        if t > 0:
            t = min(t, 1.0)
            return r * (1.0 - math.sqrt(max(0.0, 1.0 - t * t)))
    return 0.0


def hull_section(x):
    """Left-half section points (y, z) from the bottom edge to the centre line, and the cabin fraction."""
    e = end_inset(x)
    w = hull_half_width(x) - 1.6 * e
    h_deck = pl(x, DECK) - 0.9 * e
    h_cab = pl(x, CABIN)
    zb = pl(x, BOTTOM) + GROUND_Z + 0.6 * e
    for xw in WHEEL_X:
        dx = x - xw
        if abs(dx) < ARCH_R:
            zb = max(zb, math.sqrt(ARCH_R * ARCH_R - dx * dx))  # wheel centre at z = 0
    zd = h_deck + GROUND_Z
    top = max(h_deck + 0.025, h_cab) + GROUND_Z
    f = max(0.0, min(1.0, (top - zd - 0.025) / (ROOF_H - h_deck - 0.025)))
    w_roof = 0.64
    p4 = (0.75 * w + (0.885 * w - 0.75 * w) * f, zd + 0.01)  # greenhouse base (deck edge when flat)
    p6 = (0.50 * w + (w_roof - 0.50 * w) * f, zd + 0.018 + (top - 0.025 - zd - 0.018) * f)  # roof edge
    p5 = (0.5 * (p4[0] + p6[0]) + 0.03 * f, 0.5 * (p4[1] + p6[1]))  # window middle, tumblehome bulge
    pts = [
        (0.955 * w, zb),
        (w, min(max(zb + 0.02, 0.50 + GROUND_Z), 0.5 * (zb + zd - 0.05))),
        (0.99 * w, zd - 0.05),
        (0.935 * w, zd),
        p4,
        p5,
        p6,
        (0.25 * w + (0.35 - 0.25 * w) * f, top - 0.002 - 0.004 * f),
        (0.0, top),
    ]
    return pts, f


def chassis_meshes():
    xs = set()
    n = 100
    for i in range(n + 1):
        x = X_FRONT + (X_REAR - X_FRONT) * i / n
        if X_REAR + TAIL_R <= x <= X_FRONT - NOSE_R:  # the rounded ends get their own stations
            xs.add(round(x, 5))
    for xw in WHEEL_X:
        for k in range(-8, 9):
            xs.add(round(xw + ARCH_R * k / 8.0, 5))
    for x_end, r, sgn in ((X_FRONT, NOSE_R, 1.0), (X_REAR, TAIL_R, -1.0)):
        for k in range(9):
            xs.add(round(x_end - sgn * r * (1.0 - math.sin(0.5 * math.pi * k / 8.0)), 5))
    xs = sorted((x for x in xs if X_REAR <= x <= X_FRONT), reverse=True)  # front to rear
    hull = Mesh()
    grid = []
    fracs = []
    for x in xs:
        pts, f = hull_section(x)
        fracs.append(f)
        full = pts + [(-y, z) for (y, z) in reversed(pts[:-1])]  # left bottom ... centre ... right bottom
        grid.append([hull.vert((x, y, z)) for (y, z) in full])
    ncol = len(grid[0])
    for i in range(len(xs) - 1):
        for j in range(ncol - 1):
            hull.face(grid[i][j], grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1])
    # floor: the bottom chords of consecutive sections (own vertices, flat: the side panels' normals
    # stay their own), rising into the wheel arches as their ceilings; with it and the end caps the
    # shell is closed, so a renderer may cull its back faces
    floor = Mesh()
    chords = [(floor.vert(hull.v[grid[i][0]]), floor.vert(hull.v[grid[i][-1]])) for i in range(len(xs))]
    for i in range(len(xs) - 1):
        floor.face(chords[i][0], chords[i][1], chords[i + 1][1], chords[i + 1][0])
    hull.extend(floor)
    # end caps (flat normals: own vertices), fan from the section centroid
    for i, sign in ((0, +1), (len(xs) - 1, -1)):
        cap = Mesh()
        ring = [hull.v[k] for k in grid[i]]
        c = (ring[0][0], 0.0, sum(p[2] for p in ring) / len(ring))
        ci = cap.vert(c)
        ids = [cap.vert(p) for p in ring]
        for j in range(len(ids) - 1):
            if sign > 0:
                cap.face(ci, ids[j], ids[j + 1])  # front cap, normal +x
            else:
                cap.face(ci, ids[j + 1], ids[j])
        # bottom chord closes the fan
        if sign > 0:
            cap.face(ci, ids[-1], ids[0])
        else:
            cap.face(ci, ids[0], ids[-1])
        hull.extend(cap)

    # glass: offset copies of greenhouse cells (side windows, windshield, rear window)
    hn = hull.normals()
    glass = Mesh()
    cache = {}

    def gv(k):
        if k not in cache:
            cache[k] = glass.vert(add(hull.v[k], mul(hn[k], 0.005)))
        return cache[k]

    center = ncol // 2  # index of the centre-line point
    for i in range(len(xs) - 1):
        xa, xb = xs[i], xs[i + 1]
        side = fracs[i] > 0.45 and fracs[i + 1] > 0.45 and not (-1.86 < 0.5 * (xa + xb) < -1.74)
        windshield = -1.36 < 0.5 * (xa + xb) < -0.56
        rear_window = -2.92 < 0.5 * (xa + xb) < -2.40
        for j in range(ncol - 1):
            jl = j if j < center else ncol - 2 - j  # mirrored column index (left-half numbering)
            ok = (side and jl in (4, 5)) or ((windshield or rear_window) and jl in (6, 7))
            if ok:
                glass.face(gv(grid[i][j]), gv(grid[i + 1][j]), gv(grid[i + 1][j + 1]), gv(grid[i][j + 1]))
    return hull, glass


def tyre_mesh(R0, W, n_pitch=36):
    b = W / 2.0
    rr = RIM_RADIUS
    H = R0 - rr
    # profile (y, r, tread weight): from the -y bead over the crown to the +y bead
    half = [
        (0.0, R0, 1.0),
        (0.42 * b, R0, 1.0),
        (0.78 * b, R0 - 0.002, 1.0),
        (0.93 * b, R0 - 0.010, 0.6),
        (1.00 * b, R0 - 0.028, 0.0),
        (1.03 * b, R0 - 0.45 * H, 0.0),
        (1.00 * b, rr + 0.25 * H, 0.0),
        (0.93 * b, rr + 0.06 * H, 0.0),
        (0.88 * b, rr - 0.004, 0.0),
    ]
    prof = [(-y, r, t) for (y, r, t) in reversed(half[1:])] + [(y, r, t) for (y, r, t) in half]
    # angular samples: block top, block top, groove bottom, groove bottom per pitch
    fr = [0.0, 0.52, 0.62, 0.90]
    angs = []
    for p in range(n_pitch):
        for k, a in enumerate(fr):
            angs.append((2 * math.pi * (p + a) / n_pitch, k >= 2))
    depth = 0.008
    m = Mesh()
    idx = []
    for (phi, groove) in angs:
        row = []
        for (y, r, t) in prof:
            rad = r - (depth * t if groove else 0.0)
            row.append(m.vert((rad * math.cos(phi), y, rad * math.sin(phi))))
        idx.append(row)
    na = len(angs)
    for k in range(na):
        k2 = (k + 1) % na
        for j in range(len(prof) - 1):
            m.face(idx[k][j], idx[k][j + 1], idx[k2][j + 1], idx[k2][j])
    # The inner cylinder from bead to bead (own vertices: a crisp edge at the beads) closes the
    # tyre into a solid, so a renderer may cull its back faces; seen through the spokes it is the
    # dark ground the silver spokes read against (the rim's barrel).
    inner = []
    for (phi, groove) in angs:
        y0, r0, _ = prof[0]
        y1, r1, _ = prof[-1]
        inner.append((m.vert((r1 * math.cos(phi), y1, r1 * math.sin(phi))),
                      m.vert((r0 * math.cos(phi), y0, r0 * math.sin(phi)))))
    for k in range(na):
        k2 = (k + 1) % na
        m.face(inner[k][0], inner[k][1], inner[k2][1], inner[k2][0])
    return m


def rim_mesh(W, n_ang=60):
    b = W / 2.0
    rr = RIM_RADIUS
    m = Mesh()
    # flanges (rim lips) on both sides, closed rings of revolution (the profile a closed loop, the
    # mirrored one traversed backwards so that both face outwards); the barrel between them is the
    # tyre's inner surface (dark), so the silver spokes stand out against it even in shadow
    lip = [(0.90 * b, rr + 0.012), (0.95 * b, rr + 0.010), (0.95 * b, rr - 0.008), (0.86 * b, rr - 0.016)]
    for prof in (lip, [(-y, r) for (y, r) in reversed(lip)]):
        idx = []
        for k in range(n_ang):
            phi = 2 * math.pi * k / n_ang
            idx.append([m.vert((r * math.cos(phi), y, r * math.sin(phi))) for (y, r) in prof])
        for k in range(n_ang):
            k2 = (k + 1) % n_ang
            for j in range(len(prof)):
                j2 = (j + 1) % len(prof)
                m.face(idx[k][j], idx[k][j2], idx[k2][j2], idx[k2][j])

    def prism(corners):
        """corners: 8 points, bottom quad (0..3) at -y, top quad (4..7) at +y; flat faces wound outwards."""
        quads = [(0, 1, 2, 3), (4, 7, 6, 5), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0)]
        for q in quads:
            ids = [m.vert(corners[i]) for i in q]
            m.face(*ids)

    # five spokes, tapered, in the wheel's mid plane (symmetric about y = 0)
    r0, r1 = 0.06, rr - 0.002  # from inside the hub to inside the tyre's inner surface (rr − 0.004)
    t = 0.016  # half thickness in y
    for s in range(5):
        phi = 2 * math.pi * s / 5 + math.pi / 2  # one spoke straight up at zero angle
        er = (math.cos(phi), 0.0, math.sin(phi))
        et = (-math.sin(phi), 0.0, math.cos(phi))
        c = []
        for y in (-t, t):
            pts = [add(add(mul(er, r0), mul(et, -0.030)), (0, y, 0)),
                   add(add(mul(er, r1), mul(et, -0.017)), (0, y, 0)),
                   add(add(mul(er, r1), mul(et, 0.017)), (0, y, 0)),
                   add(add(mul(er, r0), mul(et, 0.030)), (0, y, 0))]
            c.extend(pts)
        prism(c)
    # hub: short closed cylinder along y
    nh = 20
    rh = 0.075
    hub = Mesh()
    top, bot = [], []
    for k in range(nh):
        phi = 2 * math.pi * k / nh
        top.append((rh * math.cos(phi), 0.035, rh * math.sin(phi)))
        bot.append((rh * math.cos(phi), -0.035, rh * math.sin(phi)))
    for k in range(nh):  # side (own vertices per face pair for a crisp edge with the caps)
        k2 = (k + 1) % nh
        hub.face(hub.vert(bot[k]), hub.vert(top[k]), hub.vert(top[k2]), hub.vert(bot[k2]))
    for ys, ring in ((0.035, top), (-0.035, bot)):
        ci = hub.vert((0.0, ys, 0.0))
        ids = [hub.vert(p) for p in ring]
        for k in range(nh):
            k2 = (k + 1) % nh
            if ys > 0:
                hub.face(ci, ids[k2], ids[k])
            else:
                hub.face(ci, ids[k], ids[k2])
    m.extend(hub)
    # five lug nuts on each face, small boxes, so the rim's rotation is readable from close up as well
    for ys in (0.035, -0.035):
        for s in range(5):
            phi = 2 * math.pi * s / 5 + math.pi / 2 + math.pi / 5
            c0 = (0.048 * math.cos(phi), ys, 0.048 * math.sin(phi))
            d = 0.009
            h = 0.012 if ys > 0 else -0.012
            pts = []
            for yy in (0.0, h) if ys > 0 else (h, 0.0):
                pts += [add(c0, (-d, yy, -d)), add(c0, (d, yy, -d)), add(c0, (d, yy, d)), add(c0, (-d, yy, d))]
            prism(pts)
    return m


def write_meshes():
    os.makedirs(MESH_DIR, exist_ok=True)
    sizes = {}
    hull, glass = chassis_meshes()
    hdr = ["generated by models/vehicle/generate.py - do not edit by hand",
           "loopsim vehicle model, frame C (origin at the front-axle wheel-centre point, x forward, y left, z up,",
           "road at z = -0.305); units m"]
    sizes["chassis.obj"] = write_obj(os.path.join(MESH_DIR, "chassis.obj"), [("body", None, hull)],
                                     hdr + ["sedan body shell: length 4.52, width 1.80, roof 1.41 above the road,",
                                            "wheelbase 2.757, wheel-arch cut-outs, closed by a floor"])
    sizes["chassis_glass.obj"] = write_obj(os.path.join(MESH_DIR, "chassis_glass.obj"), [("glass", None, glass)],
                                           hdr + ["windows: offset copies of the shell's greenhouse cells"])
    for key, label in (("front", "front 225/40 R18"), ("rear", "rear 255/35 R18")):
        t = TIRE[key]
        tyre = tyre_mesh(t["radius"], t["width"])
        rim = rim_mesh(t["width"])
        whdr = ["generated by models/vehicle/generate.py - do not edit by hand",
                "%s wheel: tyre radius %s, width %s, rim radius %s; spin axis y, centre at the origin; units m"
                % (label, fmt(t["radius"]), fmt(t["width"]), fmt(RIM_RADIUS)),
                "tread of 36 transverse grooves (8 mm deep), rim with 5 spokes; symmetric about y = 0"]
        sizes["wheel_%s_tyre.obj" % key] = write_obj(os.path.join(MESH_DIR, "wheel_%s_tyre.obj" % key),
                                                     [("tyre", None, tyre)], whdr + ["tyre (the rim is wheel_%s_rim.obj: one URDF colour per visual)" % key])
        sizes["wheel_%s_rim.obj" % key] = write_obj(os.path.join(MESH_DIR, "wheel_%s_rim.obj" % key),
                                                    [("rim", None, rim)], whdr + ["rim (the tyre is wheel_%s_tyre.obj)" % key])
    return sizes


# --------------------------------------------------------------------------------------------


def main():
    check_inertias()
    out = {}
    for variant, fname in ((20, "vehicle.urdf"), (18, "vehicle_18.urdf"), (22, "vehicle_spin.urdf")):
        text, cnt, ngc, rows = build_urdf(variant)
        with open(os.path.join(HERE, fname), "w", newline="\n") as fh:
            fh.write(text)
        out[fname] = (ngc, rows, dict(cnt.n))
    sizes = write_meshes()
    print("front strut design length %.6f m, free length %.6f m, stops %.6f / %.6f m"
          % (L_STRUT, L0_STRUT, L_STRUT - STOP_TRAVEL, L_STRUT + STOP_TRAVEL))
    print("rear spring design length %.6f m, free length %.6f m; rear damper design length %.6f m"
          % (L_RSPRING, L0_RSPRING, L_RSHOCK))
    print("front tie rod length %.6f m; lateral-link sourced axes dot %.2e" % (L_TIEROD, dot(LAT_AXIS_CHASSIS, LAT_AXIS_LINK)))
    for fname, (ngc, rows, n) in out.items():
        print("%s: ngc %d, rows %d, DOF %d  %s" % (fname, ngc, rows, ngc - rows, n))
    for k in sorted(sizes):
        print("meshes/%s: %d bytes" % (k, sizes[k]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
