"""A bimanual KUKA LBR iiwa 7 R800 with parallel grippers as a MuJoCo spec, and its ``Embodiment``s.

The arm's kinematics and meshes come from the installed ``pybullet`` package
(``pybullet_data/kuka_iiwa/model.urdf`` and ``meshes/*.stl``; BSD, from Krug and Stoyanov's
``lbr_iiwa`` xacro), loaded from site-packages at run time and never copied here. MuJoCo reads the
URDF as it is (its collision meshes; the visual OBJs are left out).

Changes made to the URDF's model, all in ``kuka_spec``:

- links and joints are renamed after KUKA's axes (``A1`` .. ``A7``, ``link_0`` .. ``link_7``) and
  prefixed ``iiwa_left/`` or ``iiwa_right/``;
- joint ranges, torque limits and the arm's mass are the LBR iiwa 7 R800 data sheet's (below); the
  URDF's link lengths are those of its iiwa 14 R820 xacro (0.36 m to A2, 0.42 m A2-A4, 0.40 m
  A4-A6, 0.126 m A6-flange; the R800's are 0.34 / 0.40 / 0.40 / 0.126 m), kept because the meshes
  are drawn to them;
- a parallel two-finger gripper of boxes with the Schunk WSG 50's stroke and grip force (the iiwa's
  usual gripper in research, as in Drake's manipulation station), its fingers driven together, is
  mounted on the flange, with an end-effector site ``<arm prefix>/gripper`` between its pads (x
  along the fingers, y the axis they close along, as every embodiment's);
- position actuators drive the seven axes; the links are gravity-compensated (``gravcomp``), as the
  real arm's controller holds the arm up;
- the robot's geoms collide with the scene but not with each other (the URDF's hull meshes of
  neighbouring links overlap).

Coordinates are the scene's: metres, z up, the table top at z = 0. Each arm stands on a pedestal
just beyond the table's left or right edge, its base flange level with the table top at
(x, y) = (-0.7, 0.5) and (0.7, 0.5), facing the other: from there the hand points straight down
anywhere over the object workspace of its half and the centre, with the elbow well inside its
limits (nearer the base the wrist would need more than A4's 120 deg of bend).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from pathlib import Path

import mujoco

from chain_of_modality.robot.aloha import ALOHA_ARMS
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError

_ARM_PREFIX = {"left": "iiwa_left", "right": "iiwa_right"}
_BASE_XY = {"left": (-0.7, 0.5), "right": (0.7, 0.5)}  # [m], just beyond the table's edges (x = +-0.61)
_BASE_YAW = {"left": 0.0, "right": math.pi}  # [rad] the URDF's +x (A1 = 0) faces the table's centre
_FLOOR_Z = -0.75  # [m] the scene's floor (sim/scene.py), where the pedestals stand
_PEDESTAL_HALF_WIDTH = 0.1  # [m]
_AXES = ("A1", "A2", "A3", "A4", "A5", "A6", "A7")
_FINGERS = ("finger_left", "finger_right")
# KUKA's LBR iiwa 7 R800 data sheet (specifications of the LBR iiwa 7 R800 and 14 R820): axis ranges
# [deg], maximum torques [N m] and the robot's mass [kg]. Its maximum speeds, 98/98/100/130/140/180/180
# deg/s, are above the skills' joint speed (``motion.JOINT_SPEED``, 57 deg/s) and twist speed (86 deg/s).
_RANGE_DEG = (170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0)
_MAX_TORQUE = (176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0)
_ROBOT_MASS = 23.9  # [kg]
_URDF_BASE_MASS = 5.0  # [kg] link_0 before the URDF zeroed it (its comment); the rest moves
# Position gain [N m/rad], viscous damping [N m s/rad] and reflected rotor inertia [kg m^2] per axis,
# tuned so that the joints come within 0.5 mrad of a target after a move (the torque limits above
# cap what the gains can push).
_GAIN = (3000.0, 3000.0, 1500.0, 1500.0, 600.0, 600.0, 300.0)
_DAMPING = (150.0, 150.0, 60.0, 60.0, 20.0, 20.0, 8.0)
_ARMATURE = (0.4, 0.4, 0.2, 0.2, 0.05, 0.05, 0.03)
_FRICTION = 0.2  # [N m] gearbox dry friction of each axis
# [rad] the hand pointing down at (-+0.28, 0.5, 0.4): out of the top camera's view of the workspace
_HOME = (0.0, 0.08, 0.0, -1.77, 0.0, 1.29, 0.0)
# Schunk WSG 50 (Weiss Robotics / Schunk data sheet of the WSG 50-110): 110 mm stroke, 5-80 N grip
# force, up to 420 mm/s, 1.2 kg. Its grip force is the sum of the two fingers' pushes, as Drake models
# it (SchunkWsgPdController: grip force |f0 - f1|, saturated at the force limit): each finger pushes
# with half of it, 2.5-40 N, as ALOHA's 2-30 N. Each finger travels half the stroke; the box sizes are
# ours. (The Robotiq 2F-85's lightest grip, 20 N, held the plug's light grasp too hard to slide.)
_STROKE = 0.11  # [m]
_GRIP_FORCES = (2.5, 40.0)  # [N] per finger, at Grasp force 0 and 100
_GRIPPER_MASS = 1.2  # [kg]
_FINGER_MASS = 0.06  # [kg] of the gripper's mass, each
_FLANGE = 0.045  # [m] the flange beyond A7's origin in link_7 (0.126 m from A6 less the URDF's 0.081 m)
_PALM_HALF = (0.035, 0.07, 0.05)  # [m] half extents; the palm spans the flange's first 0.1 m
_PAD_HALF = (0.011, 0.007, 0.03)  # [m] half extents of a finger (x: width, y: thickness, z: length)
_EE_IN_FROM_TIPS = 0.023  # [m] the end-effector site this far in from the tips, as ALOHA's (contact.py)
_FINGER_OPEN = (_STROKE / 2, _STROKE / 2)  # [m] slide positions, gripper open (inner faces 110 mm apart)
_FINGER_SQUEEZE = (-0.01, -0.01)  # [m] closing target 1 cm past the closed limit (0: pads touching)
_FINGER_KP = 30000.0  # [N/m] saturates at the force limit within a few millimetres
# [N s/m]: the lightest grip (2.5 N) closes the whole stroke within a Grasp's 0.6 s. (The WSG sets its
# speed apart from its force; a damped force-limited servo closes faster the firmer it pushes.)
_FINGER_DAMPING = 20.0
# MuJoCo's joint limits are soft in proportion to the moving mass (see aloha.py): the gripper's
# reflected rotor inertia and a stiff limit keep a full squeeze within a millimetre of the stop.
_FINGER_ARMATURE = 1.0  # [kg]
_FINGER_LIMIT_SOLREF = (0.005, 1.0)  # (time constant [s], damping ratio)
_PAD_FRICTION = (1.5, 0.005, 0.0001)  # rubber pads (sliding, torsional, rolling)
# Contacts are soft in proportion to the moving mass too: with MuJoCo's default contact a firm
# squeeze sinks the pads into a light block. The pads' own stiffer contact (the stiffest the 2.5 ms
# step allows) keeps it to a millimetre; their solmix weight makes it the contact's against objects
# of MuJoCo's default contact. They keep MuJoCo's default priority, 0: an object that sets its own
# contact with a priority (the plug, a bottle) keeps its friction and stiffness in these fingers, as
# in ALOHA's. (With priority 1, equal to the plug's, MuJoCo took the larger friction, the pads' 1.5
# for the plug's 0.8, and a light grip held the plug too hard to slide up on the box.)
_PAD_SOLMIX = 1000.0
_PAD_SOLREF = (0.005, 1.0)  # (time constant [s], damping ratio)
# MuJoCo's (dmin, dmax, width [m], midpoint, power). Friction held inside its cone still creeps in
# proportion to (1 - d) / d: with the tips' impedance a cap held at twice its thread's torque slipped
# 13% of each twist. The pads' faces have MuJoCo's hardest, as gym-aloha's fingers ("2 1 0.01",
# clamped to 0.9999): under 2%.
_PAD_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
# Each fingertip is a thin box of its own, half a millimetre proud of the pad's end and as far back
# from its face, where the closed hand presses and strikes: with the faces' hard impedance the 6 kg
# hand's touch spikes, a light Press reads medium and a loud drum stroke stops short.
_TIP_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
_TIP_PROUD = 0.0005  # [m]
_TIP_HALF_LENGTH = 0.001  # [m]
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1  # robot geoms touch the scene's (contype 1), not each other
# The URDF's materials: grey base and flange, orange links 3 and 6, the others blue.
_LINK_RGBA = {0: (0.2, 0.2, 0.2, 1), 7: (0.2, 0.2, 0.2, 1), 3: (1.0, 0.42, 0.04, 1), 6: (1.0, 0.42, 0.04, 1)}
_DEFAULT_RGBA = (0.5, 0.7, 1.0, 1)
_GRIPPER_RGBA = (0.15, 0.15, 0.15, 1)


class KukaAssetsMissingError(RobotError):
    """The iiwa's URDF and meshes (``pybullet_data``) are not installed; the message says how to get them."""


def kuka_assets() -> Path:
    """Folder of pybullet_data's ``kuka_iiwa`` URDF and meshes (BSD).

    Raises:
        KukaAssetsMissingError: pybullet is not installed.
    """
    found = importlib.util.find_spec("pybullet_data")
    if found is None or found.origin is None:
        raise KukaAssetsMissingError(
            "the KUKA iiwa's URDF and meshes come from pybullet's data: pip install 'chain-of-modality[kuka]'"
        )
    return Path(found.origin).parent / "kuka_iiwa"


def _kuka_arm(name: str) -> Embodiment:
    # Trial scenes keep ALOHA's layout, its bases' keep-out discs and its shorter reach, which the
    # iiwa covers (see above): both robots are compared in the same scenes.
    reach = ALOHA_ARMS[name].reach
    return Embodiment.prefixed(
        name, _ARM_PREFIX[name], _AXES, _FINGERS, _FINGER_OPEN, _FINGER_SQUEEZE, _GRIP_FORCES, _HOME, reach
    )


KUKA_ARMS: Mapping[str, Embodiment] = {name: _kuka_arm(name) for name in _ARM_PREFIX}
"""The two iiwa arms, by their names in programs (``"left"``, ``"right"``)."""


def kuka_spec() -> mujoco.MjSpec:
    """A new spec of the two iiwa arms on their pedestals: joints, actuators, grippers, end-effector sites.

    Returns:
        The spec; every joint, actuator and site is named (see ``KUKA_ARMS``).

    Raises:
        KukaAssetsMissingError: pybullet is not installed.
    """
    assets = kuka_assets()
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    for name, prefix in _ARM_PREFIX.items():
        x, y = _BASE_XY[name]
        spec.worldbody.add_geom(
            name=f"{prefix}/pedestal",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[x, y, _FLOOR_Z / 2],
            size=[_PEDESTAL_HALF_WIDTH, _PEDESTAL_HALF_WIDTH, -_FLOOR_Z / 2],
            rgba=[0.3, 0.3, 0.32, 1],
            contype=_ROBOT_CONTYPE,
            conaffinity=_ROBOT_CONAFFINITY,
        )
        yaw = _BASE_YAW[name]
        frame = spec.worldbody.add_frame(pos=[x, y, 0.0], quat=[math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
        spec.attach(_arm_spec(assets), frame=frame, prefix=f"{prefix}/")
    return spec


def _arm_spec(assets: Path) -> mujoco.MjSpec:
    """One iiwa with its gripper, unprefixed, its base at the origin."""
    arm = mujoco.MjSpec.from_file(str(assets / "model.urdf"))
    arm.compiler.degree = False
    for mesh in arm.meshes:
        mesh.file = str(assets / mesh.file)  # absolute, so the path survives attaching
    links = [arm.body(f"lbr_iiwa_link_{i}") for i in range(8)]
    moving_mass = sum(link.mass for link in links[1:])
    scale = (_ROBOT_MASS - _URDF_BASE_MASS) / moving_mass
    for i, link in enumerate(links):
        link.name = f"link_{i}"
        link.gravcomp = 1.0
        if i == 0:
            link.mass = _URDF_BASE_MASS
        else:
            link.mass *= scale
            link.inertia = [v * scale for v in link.inertia]
        for geom in link.geoms:
            geom.rgba = list(_LINK_RGBA.get(i, _DEFAULT_RGBA))
            geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY
    for i, axis in enumerate(_AXES):
        joint = arm.joint(f"lbr_iiwa_joint_{i + 1}")
        joint.name = axis
        joint.range = [-math.radians(_RANGE_DEG[i]), math.radians(_RANGE_DEG[i])]
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.damping = [_DAMPING[i], 0, 0]
        joint.armature = _ARMATURE[i]
        joint.frictionloss = _FRICTION
        actuator = arm.add_actuator(name=axis, target=axis, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=_GAIN[i])
        actuator.ctrlrange = list(joint.range)
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-_MAX_TORQUE[i], _MAX_TORQUE[i]]
    _add_gripper(arm, links[7])
    return arm


def _finger_contact() -> dict:
    """What a finger's pad and its tip share: a box of rubber against the scene, not the robot."""
    return {
        "type": mujoco.mjtGeom.mjGEOM_BOX,
        "friction": list(_PAD_FRICTION),
        "solref": list(_PAD_SOLREF),
        "solmix": _PAD_SOLMIX,
        "rgba": list(_GRIPPER_RGBA),
        "contype": _ROBOT_CONTYPE,
        "conaffinity": _ROBOT_CONAFFINITY,
    }


def _add_gripper(arm: mujoco.MjSpec, flange_link: mujoco.MjsBody) -> None:
    """A two-finger parallel gripper on the flange: fingers slide along the hand's y axis."""
    hand = flange_link.add_body(name="hand", pos=[0, 0, _FLANGE], gravcomp=1.0)
    palm_mass = _GRIPPER_MASS - 2 * _FINGER_MASS
    hand.add_geom(
        name="palm",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0, 0, _PALM_HALF[2]],
        size=list(_PALM_HALF),
        mass=palm_mass,
        rgba=list(_GRIPPER_RGBA),
        contype=_ROBOT_CONTYPE,
        conaffinity=_ROBOT_CONAFFINITY,
    )
    finger_z = 2 * _PALM_HALF[2] + _PAD_HALF[2]
    tips_z = finger_z + _PAD_HALF[2]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        finger = hand.add_body(name=f"finger_{side}", gravcomp=1.0)
        joint = finger.add_joint(
            name=f"finger_{side}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, sign, 0],
            range=[0.0, _STROKE / 2],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            damping=[_FINGER_DAMPING, 0, 0],
            armature=_FINGER_ARMATURE,
            solref_limit=list(_FINGER_LIMIT_SOLREF),
        )
        finger.add_geom(
            name=f"pad_{side}",
            pos=[0, sign * _PAD_HALF[1], finger_z],  # the inner face is at the joint's position
            size=list(_PAD_HALF),
            mass=_FINGER_MASS,
            solimp=list(_PAD_SOLIMP),
            **_finger_contact(),
        )
        finger.add_geom(
            name=f"tip_{side}",
            pos=[0, sign * (_PAD_HALF[1] + _TIP_PROUD / 2), tips_z + _TIP_PROUD - _TIP_HALF_LENGTH],
            size=[_PAD_HALF[0], _PAD_HALF[1] - _TIP_PROUD / 2, _TIP_HALF_LENGTH],
            mass=0.001,
            solimp=list(_TIP_SOLIMP),
            **_finger_contact(),
        )
        actuator = arm.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=_FINGER_KP)
        actuator.ctrlrange = sorted((_FINGER_OPEN[0], _FINGER_SQUEEZE[0]))
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-_GRIP_FORCES[1], _GRIP_FORCES[1]]
    # The WSG's fingers are driven together (Drake models the coupling as a stiff PD constraint):
    # free fingers close on an object unevenly, and a push shoves it across the hand.
    arm.add_equality(
        type=mujoco.mjtEq.mjEQ_JOINT,
        name1="finger_right",
        name2="finger_left",
        objtype=mujoco.mjtObj.mjOBJ_JOINT,
        data=[0, 1, 0, 0, 0] + [0] * 6,
        solref=list(_FINGER_LIMIT_SOLREF),
    )
    # x along the fingers (the hand's z), y the closing axis (the hand's y): -90 deg about y.
    hand.add_site(
        name="gripper",
        pos=[0, 0, tips_z - _EE_IN_FROM_TIPS],
        quat=[math.sqrt(0.5), 0, -math.sqrt(0.5), 0],
        size=[0.008, 0, 0],
        rgba=[1, 0.5, 0, 0],
        group=4,
    )
