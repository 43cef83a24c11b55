#!/usr/bin/env python3
"""Steps the project's robot (its URDF and TOML, not any other description) in MuJoCo, for the sim_bench
example: physics steps per second on one thread, and the trajectories of the benchmark's standing and
fixed-action scenarios, printed as one JSON object.

MuJoCo's URDF loader does not read <capsule>, so the URDF is translated to MJCF here: one body per link
(fixed joints nest a body without a joint), hinge joints with the URDF limits, explicit inertials,
collision primitives, position actuators with the same gains and effort limits, and a ground plane.
"""
import argparse
import json
import math
import time
import tomllib
import xml.etree.ElementTree as ET

import mujoco
import numpy as np


def floats(text, default="0 0 0"):
    return [float(v) for v in (text or default).split()]


def rpy_quat(rpy):
    """URDF fixed-axis roll-pitch-yaw to a MuJoCo (w, x, y, z) quaternion."""
    r, p, y = (v / 2.0 for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def frame_attrs(origin):
    xyz = floats(origin.get("xyz") if origin is not None else None)
    rpy = floats(origin.get("rpy") if origin is not None else None)
    return {"pos": " ".join(map(str, xyz)), "quat": " ".join(map(str, rpy_quat(rpy)))}


def gain(table, joint):
    matches = [v for k, v in table.items() if k in joint]
    if len(matches) != 1:
        raise ValueError(f"joint {joint}: {len(matches)} gain keys match")
    return matches[0]


def build_mjcf(urdf_path, robot, scales, dt, integrator="implicitfast"):
    urdf = ET.parse(urdf_path).getroot()
    links = {l.get("name"): l for l in urdf.findall("link")}
    joints = urdf.findall("joint")
    children = {}
    parent_joint = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
        parent_joint[j.find("child").get("link")] = j
    root = next(name for name in links if name not in parent_joint)

    mj = ET.Element("mujoco", model=robot["name"])
    ET.SubElement(mj, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(mj, "option", timestep=str(dt), integrator=integrator)
    world = ET.SubElement(mj, "worldbody")
    ET.SubElement(world, "geom", name="ground", type="plane", size="0 0 1", contype="1", conaffinity="1",
                  friction="1 0.005 0.0001")

    def add_link(parent_el, name, joint):
        attrs = {"name": name}
        if joint is not None:
            attrs.update(frame_attrs(joint.find("origin")))
        else:
            attrs["pos"] = f"0 0 {robot['spawn_height']}"
        body = ET.SubElement(parent_el, "body", attrs)
        if joint is None:
            ET.SubElement(body, "freejoint", name="root")
        elif joint.get("type") == "revolute":
            limit = joint.find("limit")
            ET.SubElement(body, "joint", name=joint.get("name"), type="hinge",
                          axis=joint.find("axis").get("xyz"),
                          range=f"{limit.get('lower')} {limit.get('upper')}")
        link = links[name]
        inertial = link.find("inertial")
        if inertial is not None:
            i = inertial.find("inertia")
            full = [float(i.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
            origin = inertial.find("origin")
            if origin is not None and any(floats(origin.get("rpy"))):
                raise ValueError(f"link {name}: rotated inertial frames are not supported")
            ET.SubElement(body, "inertial", pos=frame_attrs(origin)["pos"],
                          mass=inertial.find("mass").get("value"), fullinertia=" ".join(map(str, full)))
        for c in link.findall("collision"):
            g = c.find("geometry")[0]
            attrs = frame_attrs(c.find("origin"))
            attrs.update(contype="0", conaffinity="1", friction="1 0.005 0.0001")
            if g.tag == "box":
                attrs.update(type="box", size=" ".join(str(v / 2) for v in floats(g.get("size"))))
            elif g.tag in ("capsule", "cylinder"):
                attrs.update(type=g.tag, size=f"{g.get('radius')} {float(g.get('length')) / 2}")
            elif g.tag == "sphere":
                attrs.update(type="sphere", size=g.get("radius"))
            else:
                raise ValueError(f"unsupported geometry {g.tag}")
            ET.SubElement(body, "geom", attrs)
        for j in children.get(name, []):
            add_link(body, j.find("child").get("link"), j)

    add_link(world, root, None)
    actuators = ET.SubElement(mj, "actuator")
    efforts = {j.get("name"): float(j.find("limit").get("effort")) for j in joints if j.get("type") == "revolute"}
    for index, name in enumerate(robot["joints"]):
        kp = gain(robot["pd"]["stiffness"], name) * scales["stiffness"][index]
        kv = gain(robot["pd"]["damping"], name) * scales["damping"][index]
        e = efforts[name]
        ET.SubElement(actuators, "position", name=name, joint=name, kp=str(kp), kv=str(kv),
                      forcerange=f"{-e} {e}")
    return ET.tostring(mj, encoding="unicode")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robot", required=True, help="the robot's TOML file")
    ap.add_argument("--scenario", required=True, help="JSON file written by sim_bench")
    ap.add_argument("--steps", type=int, default=20000, help="physics steps timed")
    ap.add_argument("--integrator", default="implicitfast", help="MuJoCo integrator (Euler, implicitfast, RK4, ...)")
    args = ap.parse_args()
    with open(args.robot, "rb") as f:
        robot = tomllib.load(f)
    with open(args.scenario) as f:
        scenario = json.load(f)
    urdf_path = str(__import__("pathlib").Path(args.robot).parent / robot["urdf"])
    xml = build_mjcf(urdf_path, robot, scenario["scales"], scenario["dt"], args.integrator)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    decimation = scenario["decimation"]
    qpos_index = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in robot["joints"]]
    default = np.array([robot.get("default_pose", {}).get(n, 0.0) for n in robot["joints"]])

    def reset(lift=0.0):
        mujoco.mj_resetData(model, data)
        data.qpos[2] += lift
        data.qpos[qpos_index] = default
        mujoco.mj_forward(model, data)

    def run(name, targets_per_control_step):
        reset(scenario.get("lift", {}).get(name, 0.0))
        rows = []
        for targets in targets_per_control_step:
            data.ctrl[:] = targets
            for _ in range(decimation):
                mujoco.mj_step(model, data)
            rows.append([float(v) for v in data.qpos[:3]] + [float(data.qpos[i]) for i in qpos_index])
        return rows

    trajectories = {name: run(name, np.array(t)) for name, t in scenario["trajectories"].items()}

    reset()
    data.ctrl[:] = default
    start = time.perf_counter()
    for _ in range(args.steps):
        mujoco.mj_step(model, data)
    elapsed = time.perf_counter() - start
    print(json.dumps({
        "mujoco_version": mujoco.__version__,
        "integrator": args.integrator,
        "nbody": model.nbody, "ngeom": model.ngeom, "nv": model.nv, "mass": float(sum(model.body_mass)),
        "steps_per_second": args.steps / elapsed,
        "trajectories": trajectories,
    }))


if __name__ == "__main__":
    main()
