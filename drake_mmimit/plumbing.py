"""Package plumbing: where the models are, how a Parser finds them, the instance names.

A leaf module: it imports nothing of this package, so that the scenario, the station and
every add-on can use it without an import cycle.
"""

from __future__ import annotations

import importlib.resources
import logging
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from pydrake.multibody.parsing import Parser

PACKAGE_NAME = "drake_mmimit"
ARM_INSTANCE = "icub"
KEYBOARD_INSTANCE = "keyboard"
TEACHER_INSTANCE = "teacher"
RENDERER_NAME = "eye_renderer"
ARM_URL = f"package://{PACKAGE_NAME}/icub_left_arm.sdf"
KEYBOARD_URL = f"package://{PACKAGE_NAME}/piano_keyboard.sdf"
TAXEL_TABLE = "icub_left_hand_taxels.csv"
HAND_TEXTURE = "hand_skin.png"


def package_version() -> str:
    """This package's installed version ("unknown" when run from a source tree that is not
    installed): what a run's result records it was made with."""
    try:
        return version("drake-mmimit")
    except PackageNotFoundError:
        return "unknown"


def models_dir() -> Path:
    """The folder of this project's models (``package://drake_mmimit/``)."""
    return Path(str(importlib.resources.files("drake_mmimit.models")))


def ConfigureParser(parser: Parser) -> Parser:
    """Lets ``parser`` resolve ``package://drake_mmimit/...`` URLs; returns it."""
    if not parser.package_map().Contains(PACKAGE_NAME):
        parser.package_map().Add(PACKAGE_NAME, str(models_dir()))
    return parser


class _OurTextureIsForThePerceptionRole(logging.Filter):
    """Drops Drake's one-time notice that our hand's ``diffuse_map`` is not drawn in the
    illustration role. That is intended: the skin texture is there for the camera's optical
    flow (perception role); Meshcat shows the plain skin colour."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        return not ("diffuse_map" in message and "icub_left_arm::" in message)


_drake_logger = logging.getLogger("drake")
if not any(isinstance(f, _OurTextureIsForThePerceptionRole) for f in _drake_logger.filters):
    _drake_logger.addFilter(_OurTextureIsForThePerceptionRole())
