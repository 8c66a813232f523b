"""The project's own error types: bad input, refused where it enters.

Each message is one line that names the field, file or path and what was expected. The
``drake-mmimit`` command prints these as one line; any other exception is a bug and
shows its traceback.
"""


class InputError(ValueError):
    """Bad input to drake_mmimit (a scenario, a dataset, an input file or an output path)."""


class ConfigError(InputError):
    """A configuration value out of its range; the message names the dotted field."""


class ScenarioError(ConfigError):
    """A scenario that cannot be built; the message names the dotted field and what it expects."""


class DatasetError(InputError):
    """A dataset that cannot be used; the message names the field (and the file)."""


class InputFileError(InputError):
    """An input file (a video, a table) that is missing or cannot be read."""


class OutputPathError(InputError):
    """An output folder that cannot be written (e.g. the path is an existing file)."""
