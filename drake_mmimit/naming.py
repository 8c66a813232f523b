"""Names of systems in a diagram that holds several rigs (two robots, or two variants side by
side): every Add* function of this package takes a ``prefix``, as Drake's own builders take a
``prefix`` or ``name``, and refuses a name already taken in one line (Drake itself aborts the
process at ``Build`` on two systems of one name).
"""

from __future__ import annotations

from collections.abc import Mapping

from drake_mmimit.errors import ConfigError


def check_prefix(prefix: str) -> str:
    """``prefix`` as the Add* functions take it: a name, possibly empty, not ending in '.'."""
    if not isinstance(prefix, str) or prefix.endswith(".") or prefix != prefix.strip():
        raise ConfigError(f"prefix: expected a name such as 'left' (no trailing '.' or spaces), got {prefix!r}")
    return prefix


def prefixed(prefix: str, name: str) -> str:
    """``prefix`` + "." + ``name`` (``name`` alone when ``prefix`` is empty: one rig, the names
    it always had)."""
    return f"{prefix}.{name}" if prefix else name


def add_named(builder, name: str, system):
    """``builder.AddNamedSystem(name, system)``, refused in one line when ``name`` is taken."""
    if builder.HasSubsystemNamed(name):
        raise ConfigError(
            f"prefix: a system named {name!r} is already in the builder (give each rig a prefix of its own)"
        )
    return builder.AddNamedSystem(name, system)


def in_builder(builder, system) -> bool:
    """Whether ``system`` itself (not another of its name) was added to ``builder``."""
    name = system.get_name()
    return builder.HasSubsystemNamed(name) and builder.GetSubsystemByName(name) is system


def check_in_builder(builder, systems: Mapping[str, object]) -> None:
    """Each of ``systems`` (field -> system) is in ``builder``, refused in one line naming the
    first that is not, before anything is added (Drake's own refusal at ``Connect`` is a
    paragraph, and what was added before it stays in the builder)."""
    for field, system in systems.items():
        if not in_builder(builder, system):
            raise ConfigError(
                f"{field}: {system.get_name()!r} is not in this builder (it was added to another; "
                "build the station, the senses and what is wired to them in one builder)"
            )


def check_ports_in_builder(builder, field: str, ports: Mapping[str, object]) -> None:
    """Each port of ``ports`` (name -> InputPort or OutputPort) is on a system in ``builder``."""
    for key, port in ports.items():
        owner = port.get_system()
        if not in_builder(builder, owner):
            raise ConfigError(
                f"{field}[{key!r}]: {port.get_name()!r} is on {owner.get_name()!r}, a system not in this builder"
            )
