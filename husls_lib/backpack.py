"""The SL backpack, declared: how many Gen3 + 2F-85 arms, where each mounts, which are mirrored.

A :class:`Backpack` is a tuple of :class:`ArmMount` rows. The assembly adds one mount site per
row to the backpack frame (``assets/sl_backpack.xml``) and attaches an arm there, mirrored
through the x-z plane where the row says so; the model's index groups, the arm poses (the same
Gen3 joint vector on every arm: mirroring makes a left arm's pose the image of the right one's),
the SL mass layout (the held load split over the grippers), the balancers and the figures take
their sizes from it. :data:`TWO_ARMS` is the thesis's robot (and every shipped policy's);
:data:`FOUR_ARMS` adds a lower pair (built, rendered, held and balanced in the tests; no policy
is trained for it). Names follow the rows: arm ``k``'s joints are ``sl_<name>_joint_1..7``.

This module imports nothing from the package (constants derives its SL names from it).
"""
from __future__ import annotations

import dataclasses

GEN3_JOINTS: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, 8))  # one arm's joints, base first


@dataclasses.dataclass(frozen=True)
class ArmMount:
    """One arm on the backpack."""

    name: str                # arm name: its bodies, joints and actuators are "sl_<name>_..."
    pos: tuple               # m, mount site in the backpack body's frame
    quat: tuple              # (w, x, y, z) mount orientation: the arm base's z axis points outwards
    mirrored: bool = False   # the arm is the x-z mirror image of the (right-handed) arm asset

    @property
    def prefix(self) -> str:
        return f"sl_{self.name}_"


@dataclasses.dataclass(frozen=True)
class Backpack:
    """The arms of a backpack, in index order (joints of arm 0 first)."""

    name: str                    # backpack name (RobotConfig.backpack)
    mounts: tuple                # (ArmMount, ...)

    @property
    def n_arms(self) -> int:
        return len(self.mounts)

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.mounts)

    @property
    def arm_joints(self) -> tuple[str, ...]:
        """Every SL joint name, arm by arm (7 per arm)."""
        return tuple(m.prefix + j for m in self.mounts for j in GEN3_JOINTS)

    def bodies(self, part: str) -> dict[str, str]:
        """arm name -> body (or site) name ``sl_<name>_<part>`` (e.g. "gripper", "load", "grip")."""
        return {m.name: m.prefix + part for m in self.mounts}

    def mount(self, name: str) -> ArmMount:
        for m in self.mounts:
            if m.name == name:
                return m
        raise ValueError(f"unknown arm {name!r}; this backpack has {list(self.arm_names)}")


_OUT_LEFT, _OUT_RIGHT = (0.70710678, -0.70710678, 0.0, 0.0), (0.70710678, 0.70710678, 0.0, 0.0)
# the thesis's backpack: one arm per side at shoulder height, left arm first
TWO_ARMS = Backpack("two_arms", (ArmMount("left", (-0.02, 0.13, 0.13), _OUT_LEFT, mirrored=True),
                                 ArmMount("right", (-0.02, -0.13, 0.13), _OUT_RIGHT)))
# a second pair 0.22 m lower on the same frame (our design, for the extension exercise)
FOUR_ARMS = Backpack("four_arms", TWO_ARMS.mounts + (
    ArmMount("lower_left", (-0.02, 0.13, -0.09), _OUT_LEFT, mirrored=True),
    ArmMount("lower_right", (-0.02, -0.13, -0.09), _OUT_RIGHT)))
BACKPACKS: dict[str, Backpack] = {b.name: b for b in (TWO_ARMS, FOUR_ARMS)}


def get_backpack(name: str) -> Backpack:
    """The backpack called ``name``; ``ValueError`` naming the allowed ones."""
    if name not in BACKPACKS:
        raise ValueError(f"unknown backpack {name!r}; allowed: {list(BACKPACKS)}")
    return BACKPACKS[name]
