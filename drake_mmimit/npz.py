"""Reading the typed fields of this project's .npz files (datasets, demonstrations) with
``allow_pickle=False``: every missing or malformed field is a one-line DatasetError that
names the file and the field. Pure numpy."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from drake_mmimit.errors import DatasetError


class NpzFields:
    """The arrays of one .npz file, read field by field with a parser each."""

    def __init__(self, path: str | Path, what: str):
        self.path = Path(path)
        self.where = f"{what} file {self.path}: "
        if not self.path.is_file():
            raise DatasetError(f"{what} file: {self.path} does not exist")
        # Field by field: a field that cannot be read (an object array, which would need
        # pickle, or a damaged member) is refused by name when it is read, not before.
        self.data: dict[str, np.ndarray] = {}
        self._unreadable: dict[str, str] = {}
        try:
            with np.load(self.path, allow_pickle=False) as npz:
                for k in npz.files:
                    try:
                        self.data[k] = npz[k]
                    except ValueError as e:
                        pickled = "pickle" in str(e).lower()
                        self._unreadable[k] = (
                            "an object array, which only pickle can read (expected numbers, booleans or strings)"
                            if pickled
                            else f"unreadable ({type(e).__name__})"
                        )
                    except (zipfile.BadZipFile, EOFError, OSError) as e:
                        self._unreadable[k] = f"truncated or damaged ({type(e).__name__})"
        except (zipfile.BadZipFile, EOFError, OSError, ValueError) as e:
            raise DatasetError(self.where + f"truncated or not a {what} .npz ({type(e).__name__})") from None

    def __contains__(self, name: str) -> bool:
        return name in self.data or name in self._unreadable

    def read(self, name: str, parse: Callable[[np.ndarray], Any]) -> Any:
        """``parse(array)`` of field ``name``; a DatasetError naming it if missing or malformed."""
        if name in self._unreadable:
            raise DatasetError(self.where + f"field {name} is {self._unreadable[name]}")
        if name not in self.data:
            raise DatasetError(self.where + f"field {name} missing")
        try:
            return parse(self.data[name])
        except DatasetError as e:
            raise self.error(e) from None
        except Exception as e:  # wrong type or shape: name the field, not numpy's internals
            raise DatasetError(
                self.where + f"field {name} is malformed ({type(e).__name__}: {' '.join(str(e).split())})"
            ) from None

    def error(self, e: Exception) -> DatasetError:
        """``e`` as a DatasetError prefixed (once) with the file."""
        return DatasetError(str(e) if str(e).startswith(self.where) else self.where + str(e))


# Parsers of stored fields: each raises on the wrong type or shape.
def whole_number(a: np.ndarray) -> int:
    if a.shape != () or a.dtype.kind not in "iu":
        raise TypeError(f"expected a whole number, got {a.dtype} of shape {a.shape}")
    return int(a)


def number(a: np.ndarray) -> float:
    if a.shape != () or a.dtype.kind not in "iuf":
        raise TypeError(f"expected a number, got {a.dtype} of shape {a.shape}")
    return float(a)


def flag(a: np.ndarray) -> bool:
    if a.shape != () or a.dtype.kind != "b":
        raise TypeError(f"expected a boolean, got {a.dtype} of shape {a.shape}")
    return bool(a)


def flags(a: np.ndarray) -> np.ndarray:
    if a.ndim != 1 or a.dtype.kind != "b":
        raise TypeError(f"expected a vector of booleans, got {a.dtype} of shape {a.shape}")
    return a


def numbers(a: np.ndarray) -> np.ndarray:
    if a.dtype.kind not in "iuf":
        raise TypeError(f"expected numbers, got {a.dtype}")
    return a


def strings(a: np.ndarray) -> list[str]:
    if a.ndim != 1 or a.dtype.kind != "U":
        raise TypeError(f"expected a vector of strings, got {a.dtype} of shape {a.shape}")
    return [str(n) for n in a]


def text(a: np.ndarray) -> str:
    if a.shape != () or a.dtype.kind != "U":
        raise TypeError(f"expected a string, got {a.dtype} of shape {a.shape}")
    return str(a)


def json_value(a: np.ndarray):
    return json.loads(text(a))


def json_mapping(a: np.ndarray) -> dict:
    value = json_value(a)
    if not isinstance(value, dict):
        raise TypeError("expected a JSON mapping")
    return value
