"""The robot layer: embodiments (MJCF + named parts), inverse kinematics, the MuJoCo simulation and skills.

This package never imports ``tasks/``: tasks build a scene spec, and ``robots.RobotModel.attach``
adds a robot to it.
"""
