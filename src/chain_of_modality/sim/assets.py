"""Robot and scene assets that come from installed packages (loaded from site-packages, never copied)."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from chain_of_modality.errors import DependencyNotInstalled


def gym_aloha_assets() -> Path:
    """Folder of gym-aloha's MJCF files and meshes (Apache-2.0): the ALOHA table and ViperX arms.

    Raises:
        DependencyNotInstalled: gym-aloha is not installed.
    """
    try:
        return Path(str(importlib.resources.files("gym_aloha") / "assets"))
    except ModuleNotFoundError:
        raise DependencyNotInstalled(
            "the ALOHA table and arms come from gym-aloha's MJCF files: pip install gym-aloha"
        ) from None
