"""Names of systems in a diagram that holds several rigs (two robots, or two variants side by
side): every Add* function of this package takes a ``prefix``, as Drake's own builders take a
``prefix`` or ``name``, and refuses a name already taken in one line (Drake itself aborts the
process at ``Build`` on two systems of one name).
"""

from __future__ import annotations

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
