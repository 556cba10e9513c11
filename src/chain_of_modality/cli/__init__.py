"""The ``com`` command: parses options, calls library functions, prints results.

One module a command group: ``demo_cmds`` (inspect, force, hands, synth), ``plan_cmds`` (score,
analyze, codegen), ``robot_cmds`` (oracle, execute, run), ``report_cmds`` and ``bench_cmds``;
``options`` holds what they share, ``task_options`` the options read from the task registry, and
``app`` the Typer app and :func:`main`.
"""

import os

# MuJoCo picks its OpenGL backend when first imported, and building the commands' options imports it
# (the robots and the task registry): headless EGL (Mesa) unless the user chose one.
os.environ.setdefault("MUJOCO_GL", "egl")

from chain_of_modality.cli.app import app, main  # noqa: E402 (after MUJOCO_GL)

__all__ = ["app", "main"]
