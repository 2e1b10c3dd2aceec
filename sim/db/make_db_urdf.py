#!/usr/bin/env python3
"""Writes sim/db/db.urdf and sim/db/limits.yaml, the DB robot model, from the tables below.

The URDF is the single description of DB that both urdfdom (core) and MuJoCo 2.2 (sim) load; this
script is how it was made and how it is changed: edit a table, run the script, commit both files.

Frames: every link frame is parallel to the world at zero configuration (all rpy = 0), x forward,
y left, z up. Positions in the tables are in the paper's global body frame B: the torso frame,
origin midway between the shoulder joint centres, which stands 1.51 m above the floor at zero.
The URDF root is the pelvis (the mount); its frame is midway between the hip joint centres.
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# Key points in B (metres), for a 1.85 m, 80 kg adult.
W = (-0.03, 0.0, -0.34)    # waist (lumbar) centre
N = (-0.02, 0.0, 0.10)     # neck (C7/T1) centre
HIP_Z = -0.54
KNEE_Z = -0.99
ANKLE_Z = -1.42
SHOULDER_Y = 0.195
ELBOW_Z = -0.31
WRIST_Z = -0.57
HIP_Y = 0.095
EYE = (0.085, 0.032, 0.215)
PELVIS = (0.0, 0.0, HIP_Z)

# Joints: name, parent, child, axis in B, point on the axis in B, DB limits
# (lower deg, upper deg, velocity rad/s, effort N m, acceleration rad/s^2), human limits (deg).
# Angles are 0 standing upright, arms hanging beside the body, palms facing the thighs, looking
# ahead. Signs: flexion, abduction, external rotation, looking left/down are positive on both sides.
def side(s):
    """Mirror factor and prefix for a side: +1 left, -1 right."""
    return (1.0, "l") if s == "l" else (-1.0, "r")


JOINTS = []


def joint(name, parent, child, axis, point, db, human, mocap=True):
    JOINTS.append(dict(name=name, parent=parent, child=child, axis=axis, point=point,
                       db=db, human=human, mocap=mocap))


# Waist, walked from the pelvis (the mount) up to the torso. The z axis passes through B so that
# the torso frame is B itself.
joint("waist_pitch", "pelvis", "waist_link1", (0, 1, 0), W, (-20, 45, 2.5, 250, 25), (-30, 90))
joint("waist_roll", "waist_link1", "waist_link2", (1, 0, 0), W, (-20, 20, 2.5, 250, 25), (-35, 35))
joint("waist_yaw", "waist_link2", "torso", (0, 0, 1), (0.0, 0.0, 0.0), (-30, 30, 2.5, 200, 25), (-45, 45))
joint("neck_pitch", "torso", "neck_link1", (0, 1, 0), N, (-30, 45, 4.0, 40, 40), (-60, 70))
joint("neck_roll", "neck_link1", "neck_link2", (1, 0, 0), N, (-30, 30, 4.0, 40, 40), (-45, 45))
joint("neck_yaw", "neck_link2", "head", (0, 0, 1), N, (-60, 60, 4.0, 40, 40), (-80, 80))
for s in ("l", "r"):
    m, p = side(s)
    e = (EYE[0], m * EYE[1], EYE[2])
    joint(f"{p}_eye_pan", "head", f"{p}_eye_link", (0, 0, 1), e, (-30, 30, 8.0, 2, 100), (-45, 45), False)
    joint(f"{p}_eye_tilt", f"{p}_eye_link", f"{p}_eye", (0, 1, 0), e, (-25, 25, 8.0, 2, 100), (-40, 40), False)
for s in ("l", "r"):
    m, p = side(s)
    sh = (0.0, m * SHOULDER_Y, 0.0)
    el = (0.0, m * SHOULDER_Y, ELBOW_Z)
    wr = (0.0, m * SHOULDER_Y, WRIST_Z)
    joint(f"{p}_shoulder_flex", "torso", f"{p}_shoulder_link1", (0, -1, 0), sh, (-40, 150, 5.0, 90, 50), (-60, 180))
    joint(f"{p}_shoulder_abd", f"{p}_shoulder_link1", f"{p}_shoulder_link2", (m, 0, 0), sh, (-10, 150, 5.0, 90, 50), (-30, 180))
    joint(f"{p}_shoulder_rot", f"{p}_shoulder_link2", f"{p}_upper_arm", (0, 0, m), sh, (-60, 80, 5.0, 60, 50), (-70, 90))
    joint(f"{p}_elbow", f"{p}_upper_arm", f"{p}_lower_arm", (0, -1, 0), el, (0, 135, 6.0, 60, 60), (0, 150))
    joint(f"{p}_wrist_flex", f"{p}_lower_arm", f"{p}_wrist_link", (-m, 0, 0), wr, (-50, 60, 6.0, 20, 60), (-70, 80), False)
    joint(f"{p}_wrist_dev", f"{p}_wrist_link", f"{p}_hand", (0, -1, 0), wr, (-15, 25, 6.0, 20, 60), (-20, 30), False)
for s in ("l", "r"):
    m, p = side(s)
    hp = (0.0, m * HIP_Y, HIP_Z)
    kn = (0.0, m * HIP_Y, KNEE_Z)
    an = (0.0, m * HIP_Y, ANKLE_Z)
    joint(f"{p}_hip_flex", "pelvis", f"{p}_hip_link", (0, -1, 0), hp, (-20, 100, 4.0, 250, 30), (-30, 120))
    joint(f"{p}_hip_abd", f"{p}_hip_link", f"{p}_upper_leg", (m, 0, 0), hp, (-20, 40, 4.0, 250, 30), (-30, 45))
    joint(f"{p}_knee", f"{p}_upper_leg", f"{p}_lower_leg", (0, 1, 0), kn, (0, 110, 5.0, 200, 40), (0, 120))
    joint(f"{p}_ankle", f"{p}_lower_leg", f"{p}_foot", (0, -1, 0), an, (-40, 15, 5.0, 120, 40), (-50, 20))

# Links: mass (kg), centre of mass in B, inertia shape, collision shapes (in B).
# Shapes: ("cyl", a, b, r): cylinder from point a to point b with radius r, with spheres of radius r
# at both ends (URDF has no capsule); ("box", centre, size); ("sph", centre, r).
DUMMY_MASS = 0.05


def cap(a, b, r):
    return ("cyl", a, b, r)


LINKS = {
    "pelvis": (11.0, (0.0, 0.0, -0.47), [cap((0, -0.05, -0.47), (0, 0.05, -0.47), 0.095)]),
    "torso": (27.0, (-0.01, 0.0, -0.16), [cap((-0.01, -0.04, -0.09), (-0.01, 0.04, -0.09), 0.11),
                                          cap((-0.02, 0.0, -0.25), (-0.02, 0.0, -0.17), 0.10)]),
    "head": (5.5, (0.01, 0.0, 0.24), [("sph", (0.0, 0.0, 0.245), 0.105)]),
}
for s in ("l", "r"):
    m, p = side(s)
    y = m * SHOULDER_Y
    yh = m * HIP_Y
    LINKS[f"{p}_upper_arm"] = (2.3, (0.0, y, -0.14), [cap((0, y, -0.07), (0, y, -0.25), 0.042)])
    LINKS[f"{p}_lower_arm"] = (1.4, (0.0, y, -0.43), [cap((0, y, -0.36), (0, y, -0.53), 0.034)])
    LINKS[f"{p}_hand"] = (0.55, (0.0, y, -0.66), [("box", (0.0, y, -0.665), (0.08, 0.03, 0.15))])
    LINKS[f"{p}_upper_leg"] = (9.0, (0.0, yh, -0.74), [cap((0, yh, -0.65), (0, yh, -0.91), 0.062)])
    LINKS[f"{p}_lower_leg"] = (3.7, (0.0, yh, -1.18), [cap((0, yh, -1.06), (0, yh, -1.36), 0.048)])
    LINKS[f"{p}_foot"] = (1.1, (0.06, yh, -1.46), [("box", (0.06, yh, -1.465), (0.26, 0.09, 0.09))])
    LINKS[f"{p}_eye"] = (0.01, (EYE[0], m * EYE[1], EYE[2]), [])

CHILD_POINT = {j["child"]: j["point"] for j in JOINTS}


def link_origin(name):
    """Position of a link frame in B at zero configuration."""
    return PELVIS if name == "pelvis" else CHILD_POINT[name]


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def fmt(v):
    return " ".join(f"{x:.6g}" if abs(x) > 1e-12 else "0" for x in v)


def inertia(mass, shapes):
    """Diagonal inertia about the COM, from the first shape as a solid of the link's mass."""
    if not shapes:
        r = 0.01
        i = 0.4 * mass * r * r
        return (i, i, i)
    s = shapes[0]
    if s[0] == "sph":
        i = 0.4 * mass * s[2] ** 2
        return (i, i, i)
    if s[0] == "box":
        x, y, z = s[2]
        return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
    a, b, r = s[1], s[2], s[3]
    d = sub(b, a)
    length = math.sqrt(sum(x * x for x in d)) + 2 * r
    axial = 0.5 * mass * r * r
    trans = mass * (3 * r * r + length * length) / 12
    ax = max(range(3), key=lambda k: abs(d[k]))
    return tuple(axial if k == ax else trans for k in range(3))


def collision_xml(shapes, origin):
    out = []
    for s in shapes:
        if s[0] == "sph":
            out.append(f'    <collision><origin xyz="{fmt(sub(s[1], origin))}"/>'
                       f'<geometry><sphere radius="{s[2]:.6g}"/></geometry></collision>')
        elif s[0] == "box":
            out.append(f'    <collision><origin xyz="{fmt(sub(s[1], origin))}"/>'
                       f'<geometry><box size="{fmt(s[2])}"/></geometry></collision>')
        else:
            a, b, r = s[1], s[2], s[3]
            d = sub(b, a)
            length = math.sqrt(sum(x * x for x in d))
            c = tuple((x + y) / 2 for x, y in zip(a, b))
            ax = max(range(3), key=lambda k: abs(d[k]))
            rpy = {0: "0 1.5707963267949 0", 1: "1.5707963267949 0 0", 2: "0 0 0"}[ax]
            out.append(f'    <collision><origin xyz="{fmt(sub(c, origin))}" rpy="{rpy}"/>'
                       f'<geometry><cylinder radius="{r:.6g}" length="{length:.6g}"/></geometry></collision>')
            for e in (a, b):
                out.append(f'    <collision><origin xyz="{fmt(sub(e, origin))}"/>'
                           f'<geometry><sphere radius="{r:.6g}"/></geometry></collision>')
    return out


def link_xml(name):
    origin = link_origin(name)
    if name in LINKS:
        mass, com, shapes = LINKS[name]
    else:
        mass, com, shapes = DUMMY_MASS, origin, []
    ixx, iyy, izz = inertia(mass, shapes)
    lines = [f'  <link name="{name}">',
             f'    <inertial><origin xyz="{fmt(sub(com, origin))}"/><mass value="{mass:.6g}"/>'
             f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>']
    for c in collision_xml(shapes, origin):
        lines.append(c.replace("<collision>", "<visual>").replace("</collision>", "</visual>"))
    lines += collision_xml(shapes, origin)
    lines.append("  </link>")
    return lines


def main():
    out = ['<?xml version="1.0"?>',
           "<!-- DB, the 30-DOF hydraulic humanoid, mounted at the pelvis. Generated by make_db_urdf.py;",
           "     edit the tables there, not this file. Units: m, kg, rad, rad/s, N m. -->",
           '<robot name="db">',
           "  <mujoco>",
           '    <compiler angle="radian" fusestatic="false" discardvisual="true" balanceinertia="true"/>',
           "  </mujoco>"]
    out += link_xml("pelvis")
    for j in JOINTS:
        out += link_xml(j["child"])
    for j in JOINTS:
        lo, hi, vel, eff, _ = j["db"]
        origin = sub(link_origin(j["child"]), link_origin(j["parent"]))
        out += [f'  <joint name="{j["name"]}" type="revolute">',
                f'    <parent link="{j["parent"]}"/><child link="{j["child"]}"/>',
                f'    <origin xyz="{fmt(origin)}" rpy="0 0 0"/><axis xyz="{fmt(j["axis"])}"/>',
                f'    <limit lower="{math.radians(lo):.6f}" upper="{math.radians(hi):.6f}" '
                f'velocity="{vel:g}" effort="{eff:g}"/>',
                '    <dynamics damping="0.5"/>',
                "  </joint>"]
    out.append("</robot>")
    with open(os.path.join(HERE, "db.urdf"), "w") as f:
        f.write("\n".join(out) + "\n")

    y = ["# DB joint limits beside db.urdf. Generated by make_db_urdf.py; edit the tables there.",
         "# human: the performer's range (IK bounds, paper Eq. 10), degrees, from published ranges of motion.",
         "# db_acceleration: DB's acceleration limit (rad/s^2), which URDF cannot hold. DB's position,",
         "# velocity and effort limits are in db.urdf.",
         "# mocap: whether motion capture drives the joint (paper Table 1); the others are held or rule-driven.",
         "units: {angle: deg, acceleration: rad/s^2}",
         "joints:"]
    for j in JOINTS:
        lo, hi = j["human"]
        y.append(f'  {j["name"]}: {{human: [{lo}, {hi}], db_acceleration: {j["db"][4]}, '
                 f'mocap: {"true" if j["mocap"] else "false"}}}')
    with open(os.path.join(HERE, "limits.yaml"), "w") as f:
        f.write("\n".join(y) + "\n")
    total = sum(v[0] for v in LINKS.values()) + DUMMY_MASS * (len(JOINTS) + 1 - len(LINKS))
    print(f"wrote db.urdf ({len(JOINTS)} joints, {total:.2f} kg) and limits.yaml", file=sys.stderr)


if __name__ == "__main__":
    main()
