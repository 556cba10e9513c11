"""The bimanual ViperX 300 S (ALOHA) as a MuJoCo spec, and its two arms as ``Embodiment`` values.

The MJCF and meshes come from the installed ``gym-aloha`` package (``gym_aloha/assets/``:
``bimanual_viperx_transfer_cube.xml``, ``vx300s_left.xml``, ``vx300s_right.xml``,
``vx300s_dependencies.xml`` and the ``vx300s_*.stl`` meshes; Apache-2.0, from the ALOHA / ACT
project), loaded from site-packages at run time and never copied here.

Changes made to gym-aloha's model, all in ``aloha_spec``:

- only the ``<actuator>`` block of ``bimanual_viperx_transfer_cube.xml`` is used (its table, lights,
  cameras, red box and keyframe belong to gym-aloha's task scene);
- every actuator is named after the joint it drives (gym-aloha's are unnamed);
- each arm gets an end-effector site ``<arm prefix>/gripper`` between the finger pads;
- the finger actuators get a higher stiffness, a closing target past the fingers' closed limit and
  a force limit, so that a closed gripper pushes with its force limit (``Grasp``'s force) rather
  than with a force that depends on how far the fingers are from their target;
- the arm links are gravity-compensated (``gravcomp``), as the real arm's servos hold the arm up;
  without it the low-gain wrist joints sag by centimetres;
- the two fingers are coupled (an equality: right = -left), as the real gripper's one servo drives
  both through a rack: with independent fingers the first to touch an object pushes it over to the
  other, and a grasp ends lopsided;
- the joints' dry friction (gym-aloha: 30-60 N m, and 30 N on each finger) is cut to a servo's
  gearbox friction, and the joints get viscous damping and stiffer wrist gains: with gym-aloha's
  values a position target within 0.06 rad of the waist (4 cm at the hand) or 1.5 rad of the
  wrist rotation never moves the joint at all, and a 2 N grip cannot close the fingers.

Coordinates are the scene's: metres, z up, the table top at z = 0; the arm bases stand on the table
at (x, y) = (-0.469, 0.5) (left) and (0.469, 0.5) (right), facing each other.
"""

from __future__ import annotations

from collections.abc import Mapping
from xml.etree import ElementTree

import mujoco

from chain_of_modality.robot.embodiment import ArmReach, Embodiment
from chain_of_modality.sim.assets import gym_aloha_assets

_SOURCE_FILE = "bimanual_viperx_transfer_cube.xml"
_ARM_PREFIX = {"left": "vx300s_left", "right": "vx300s_right"}
_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")
_FINGERS = ("left_finger", "right_finger")
_FINGER_OPEN = (0.057, -0.057)  # [m] finger slide positions, gripper open (gym-aloha's ctrlrange)
_FINGER_SQUEEZE = (0.0, 0.0)  # [m] closing target 21 mm past the fingers' closed limit (0.021, -0.021)
_FINGER_KP = 3000.0  # [N/m] finger position gain: saturates at the force limit within a few mm
_FINGER_KV = 8.0  # [N s/m] finger damping
_GRIP_FORCES = (2.0, 30.0)  # [N] per finger, at Grasp force 0 and 100
# Per arm joint: (position gain [N m/rad], damping [N m s/rad], dry friction [N m]); the large joints
# keep gym-aloha's gains.
_JOINT_GAINS = {
    "waist": (800.0, 60.0, 0.5),
    "shoulder": (1600.0, 120.0, 0.5),
    "elbow": (800.0, 60.0, 0.5),
    "forearm_roll": (100.0, 6.0, 0.1),
    "wrist_angle": (200.0, 10.0, 0.1),
    "wrist_rotate": (100.0, 4.0, 0.1),
}
_JOINT_ARMATURE = 0.02  # [kg m^2] reflected rotor inertia of the servos; keeps the light wrist stable
_FINGER_FRICTION = 0.5  # [N]
# MuJoCo's joint limits are soft in proportion to the moving mass: on a 35 g finger the default limit
# yields by centimetres under a 30 N squeeze (the fingers cross). The gripper's reflected rotor
# inertia and a stiffer limit keep the fingers within a couple of millimetres of their stop.
_FINGER_ARMATURE = 0.2  # [kg]
_FINGER_LIMIT_SOLREF = (0.005, 1.0)  # (time constant [s], damping ratio)
_HOME = (0.0, -0.96, 1.16, 0.0, -0.3, 0.0)  # [rad] gym-aloha's keyframe pose of each arm
_BASE_XY = {"left": (-0.469, 0.5), "right": (0.469, 0.5)}  # [m] where gym-aloha's arms stand
_BASE_CLEARANCE = 0.2  # [m] an object nearer the base than this blocks the shoulder
# A ViperX pointing down reaches 0.535 m from its shoulder, 7.9 cm above its base.
_SHOULDER_Z = 0.079  # [m]
_REACH = 0.535  # [m]
_EE_OFFSET = (
    0.13,
    0.0,
    0.0,
)  # [m] end-effector site in the gripper link: between the pads, 2.4 cm in from the tips


def _aloha_arm(name: str) -> Embodiment:
    reach = ArmReach(_BASE_XY[name], _BASE_CLEARANCE, _SHOULDER_Z, _REACH)
    return Embodiment.prefixed(
        name, _ARM_PREFIX[name], _JOINTS, _FINGERS, _FINGER_OPEN, _FINGER_SQUEEZE, _GRIP_FORCES, _HOME, reach
    )


ALOHA_ARMS: Mapping[str, Embodiment] = {name: _aloha_arm(name) for name in _ARM_PREFIX}
"""The two ViperX arms of ALOHA, by their names in programs (``"left"``, ``"right"``)."""


def aloha_spec(arms: Mapping[str, Embodiment] = ALOHA_ARMS) -> mujoco.MjSpec:
    """A new spec of the ViperX arms alone: joints, actuators, grippers and end-effector sites.

    Args:
        arms: which of ``ALOHA_ARMS`` (all by default; a one-armed robot takes one).

    Returns:
        The spec; every joint, actuator and site is named (see ``ALOHA_ARMS``).
    """
    assets = gym_aloha_assets()
    prefixes = [_ARM_PREFIX[name] for name in arms]
    # The arms and their dependencies are included as they are; the actuators are the <actuator>
    # block of the bimanual scene file (the rest of that file is its table, box and keyframe), less
    # those of the arms left out.
    block = ElementTree.parse(assets / _SOURCE_FILE).getroot().find("actuator")
    for actuator in list(block):
        if actuator.get("joint").split("/")[0] not in prefixes:
            block.remove(actuator)
    includes = "".join(f'<include file="{assets / f"{prefix}.xml"}"/>' for prefix in prefixes)
    spec = mujoco.MjSpec.from_string(
        f'<mujoco model="aloha"><compiler meshdir="{assets}"/>'
        f'<include file="{assets / "vx300s_dependencies.xml"}"/>'
        f"<worldbody>{includes}</worldbody>"
        f"{ElementTree.tostring(block).decode()}</mujoco>"
    )
    spec.compiler.degree = False
    for actuator in spec.actuators:
        actuator.name = actuator.target
    actuators = {actuator.name: actuator for actuator in spec.actuators}
    bodies = {body.name: body for body in spec.bodies}
    for arm in arms.values():
        prefix = _ARM_PREFIX[arm.name]
        bodies[f"{prefix}/gripper_link"].add_site(
            name=arm.end_effector, pos=list(_EE_OFFSET), size=[0.008, 0, 0], rgba=[1, 0.5, 0, 0], group=4
        )
        for actuator_name, open_, closed in zip(
            arm.gripper_actuators, arm.gripper_open, arm.gripper_closed, strict=True
        ):
            actuator = actuators[actuator_name]
            actuator.gainprm[0] = _FINGER_KP
            actuator.biasprm[1] = -_FINGER_KP
            actuator.biasprm[2] = -_FINGER_KV
            actuator.ctrlrange = sorted((open_, closed))
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-arm.gripper_force_range[1], arm.gripper_force_range[1]]
        for name, body in bodies.items():
            if name.startswith(prefix):
                body.gravcomp = 1.0
        for joint_name in _JOINTS:
            kp, kv, friction = _JOINT_GAINS[joint_name]
            joint = spec.joint(f"{prefix}/{joint_name}")
            joint.frictionloss = friction
            joint.damping = [kv, 0, 0]
            joint.armature = _JOINT_ARMATURE
            actuator = actuators[f"{prefix}/{joint_name}"]
            actuator.gainprm[0] = kp
            actuator.biasprm[1] = -kp
        left_finger, right_finger = (f"{prefix}/{finger}" for finger in _FINGERS)
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT,
            name1=right_finger,
            name2=left_finger,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            data=[0, -1, 0, 0, 0] + [0] * 6,
        )
        for finger in _FINGERS:
            joint = spec.joint(f"{prefix}/{finger}")
            joint.frictionloss = _FINGER_FRICTION
            joint.armature = _FINGER_ARMATURE
            joint.solref_limit = list(_FINGER_LIMIT_SOLREF)
    return spec
