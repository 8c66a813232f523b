"""SensorimotorDataset: the learned sensorimotor representation (paper Eq. 2-6).

Pure numpy, no pydrake. Named modality blocks S_m (rows_m x N), the actuation primitives
matrix A (J x N), the return-stroke samples beside them, where each stroke started (the
sensed state at its start: the posture a column was babbled at), and what is needed to use or
compare them: joint names and limits, the normalisation of each modality as data (e.g.
vision: ``{"kind": "image", "width": 320, "height": 240}``, see
:func:`drake_mmimit.senses.ModalityNormalisation`), the primitive duration, and where they
came from (provenance: the seed and the whole scenario as YAML, which
``LoadScenario(data=...)`` rebuilds). Saved as .npz with a schema version, read with
allow_pickle=False, written atomically; every malformed field is a one-line
:class:`~drake_mmimit.errors.DatasetError` naming it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_mmimit.errors import DatasetError
from drake_mmimit.io import write_atomic
from drake_mmimit.npz import NpzFields, flag, flags, json_value, number, numbers, strings, whole_number

SCHEMA_VERSION = 3  # 2: normalisation as data (a mapping per modality), not prose; 3: where each stroke started


@dataclass
class SensorimotorDataset:
    blocks: dict[str, np.ndarray]
    A: np.ndarray
    joint_names: list[str]
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    duration: float
    normalisation: dict[str, dict] = field(default_factory=dict)
    valid: np.ndarray | None = None
    return_blocks: dict[str, np.ndarray] = field(default_factory=dict)
    A_return: np.ndarray | None = None
    return_valid: np.ndarray | None = None
    provenance: list[dict] = field(default_factory=list)  # [{"seed":..., "scenario_yaml":..., "n":...}]
    # The sensed state where each column's stroke started (rows x N, and rows x returns), per
    # modality: empty when not recorded (a synthetic dataset); the recorder keeps them.
    start_blocks: dict[str, np.ndarray] = field(default_factory=dict)
    return_start_blocks: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        self.A = _matrix(self.A, "A")
        if not isinstance(self.blocks, dict) or not isinstance(self.return_blocks, dict):
            raise DatasetError("blocks/return_blocks: expected mappings of modality name -> matrix")
        for name, block in [*self.blocks.items(), *self.return_blocks.items()]:
            _matrix(np.atleast_2d(np.asarray(block, dtype=float)), f"blocks[{name!r}]")
        if self.A_return is not None:
            A_return = np.asarray(self.A_return, dtype=float)
            if A_return.size and (A_return.ndim != 2 or A_return.shape[0] != self.A.shape[0]):
                raise DatasetError(f"A_return: expected a {self.A.shape[0]} x n matrix, got shape {A_return.shape}")
        if not isinstance(self.normalisation, dict) or not all(
            isinstance(v, dict) for v in self.normalisation.values()
        ):
            raise DatasetError("normalisation: expected a mapping of modality -> mapping (see ModalityNormalisation)")
        if not isinstance(self.provenance, list) or not all(isinstance(p, dict) for p in self.provenance):
            raise DatasetError("provenance: expected a list of mappings")
        self.blocks = {k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in self.blocks.items()}
        self.return_blocks = {k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in self.return_blocks.items()}
        if not isinstance(self.start_blocks, dict) or not isinstance(self.return_start_blocks, dict):
            raise DatasetError("start_blocks/return_start_blocks: expected mappings of modality name -> matrix")
        self.start_blocks = {k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in self.start_blocks.items()}
        self.return_start_blocks = {
            k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in self.return_start_blocks.items()
        }
        self.joint_lower = np.asarray(self.joint_lower, dtype=float)
        self.joint_upper = np.asarray(self.joint_upper, dtype=float)
        self.joint_names = list(self.joint_names)
        if self.valid is None:
            self.valid = np.ones(self.N, dtype=bool)
        self.valid = np.asarray(self.valid, dtype=bool)
        if self.A_return is None:
            self.A_return = np.zeros((self.J, 0))
        self.A_return = np.asarray(self.A_return, dtype=float).reshape(self.J, -1)
        if self.return_valid is None:
            self.return_valid = np.ones(self.A_return.shape[1], dtype=bool)
        self.return_valid = np.asarray(self.return_valid, dtype=bool)
        self.validate()

    # -- shape and checks --------------------------------------------------------------
    @property
    def N(self) -> int:
        return self.A.shape[1]

    @property
    def J(self) -> int:
        return self.A.shape[0]

    @property
    def modalities(self) -> list[str]:
        return list(self.blocks)

    @property
    def seed(self) -> int | None:
        return self.provenance[0].get("seed") if self.provenance else None

    def validate(self) -> None:
        if self.A.ndim != 2:
            raise DatasetError(f"A: expected a J x N matrix, got shape {self.A.shape}")
        if not self.blocks:
            raise DatasetError("blocks: expected at least one modality")
        if len(self.joint_names) != self.J:
            raise DatasetError(f"joint_names: expected {self.J} names (rows of A), got {len(self.joint_names)}")
        for name in ("joint_lower", "joint_upper"):
            if getattr(self, name).shape != (self.J,):
                raise DatasetError(f"{name}: expected {self.J} values, got shape {getattr(self, name).shape}")
        for name, block in self.blocks.items():
            if block.shape[1] != self.N:
                raise DatasetError(f"blocks[{name!r}]: expected {self.N} columns (as A), got {block.shape[1]}")
        if self.valid.shape != (self.N,):
            raise DatasetError(f"valid: expected {self.N} flags, got shape {self.valid.shape}")
        n_ret = self.A_return.shape[1]
        if self.return_blocks and set(self.return_blocks) != set(self.blocks):
            raise DatasetError(f"return_blocks: expected the modalities {self.modalities}")
        for name, block in self.return_blocks.items():
            if block.shape != (self.blocks[name].shape[0], n_ret):
                raise DatasetError(f"return_blocks[{name!r}]: expected shape {(self.blocks[name].shape[0], n_ret)}")
        if self.return_valid.shape != (n_ret,):
            raise DatasetError(f"return_valid: expected {n_ret} flags, got shape {self.return_valid.shape}")
        if self.start_blocks and set(self.start_blocks) != set(self.blocks):
            raise DatasetError(f"start_blocks: expected the modalities {self.modalities}")
        for name, block in self.start_blocks.items():
            if block.shape != self.blocks[name].shape:
                raise DatasetError(f"start_blocks[{name!r}]: expected shape {self.blocks[name].shape}")
        if self.return_start_blocks and (not self.start_blocks or set(self.return_start_blocks) != set(self.blocks)):
            raise DatasetError(f"return_start_blocks: expected the modalities {self.modalities}, beside start_blocks")
        for name, block in self.return_start_blocks.items():
            if block.shape != (self.blocks[name].shape[0], n_ret):
                raise DatasetError(
                    f"return_start_blocks[{name!r}]: expected shape {(self.blocks[name].shape[0], n_ret)}"
                )
        arrays = {
            "A": self.A,
            "A_return": self.A_return,
            "joint_lower": self.joint_lower,
            "joint_upper": self.joint_upper,
        }
        arrays.update({f"blocks[{k!r}]": v for k, v in self.blocks.items()})
        arrays.update({f"return_blocks[{k!r}]": v for k, v in self.return_blocks.items()})
        arrays.update({f"start_blocks[{k!r}]": v for k, v in self.start_blocks.items()})
        arrays.update({f"return_start_blocks[{k!r}]": v for k, v in self.return_start_blocks.items()})
        for name, array in arrays.items():
            if not np.all(np.isfinite(array)):
                raise DatasetError(f"{name}: contains NaN or infinite values")
        if not self.duration > 0:
            raise DatasetError(f"duration: expected d > 0 s, got {self.duration}")

    # -- the paper's matrices ----------------------------------------------------------
    def S(self, modalities: Sequence[str] | None = None, include_return: bool = False) -> np.ndarray:
        """The multimodal sensory matrix of Eq. 5: the chosen blocks stacked (rows), with the
        return-stroke columns appended when ``include_return``."""
        names = self.modalities if modalities is None else list(modalities)
        unknown = [n for n in names if n not in self.blocks]
        if unknown:
            raise DatasetError(f"modalities: unknown {unknown}, expected some of {self.modalities}")
        S = np.vstack([self.blocks[n] for n in names])
        if include_return and self.A_return.shape[1]:
            S = np.hstack([S, np.vstack([self.return_blocks[n] for n in names])])
        return S

    @property
    def has_starts(self) -> bool:
        """Whether the dataset records where each stroke started (:meth:`starts`)."""
        return bool(self.start_blocks)

    def starts(self, modalities: Sequence[str] | None = None, include_return: bool = False) -> np.ndarray:
        """Where each column's stroke started, stacked like :meth:`S` (the same columns)."""
        if not self.has_starts:
            raise DatasetError("start_blocks: the dataset does not record where its strokes started (babble again)")
        names = self.modalities if modalities is None else list(modalities)
        unknown = [n for n in names if n not in self.blocks]
        if unknown:
            raise DatasetError(f"modalities: unknown {unknown}, expected some of {self.modalities}")
        S0 = np.vstack([self.start_blocks[n] for n in names])
        if include_return and self.A_return.shape[1]:
            S0 = np.hstack([S0, np.vstack([self.return_start_blocks[n] for n in names])])
        return S0

    def states(self, modalities: Sequence[str] | None = None) -> np.ndarray:
        """The sensed states babbling visited (paper II-C infers "the state s_m2 given s_m1"
        from them): each valid stroke's start, middle and end (the middle is the return's
        start, the end the return's start plus its change), stacked like :meth:`S` (rows x K),
        one column per distinct state (the end of a stroke is the next one's start). These are
        the eye's frames while babbling (one before each half-stroke's sample). A DatasetError
        (babble again) when the dataset does not record where its strokes started."""
        if not self.has_starts or not self.return_start_blocks:
            raise DatasetError(
                "start_blocks: the dataset does not record the states its strokes visited (babble again)"
            )
        names = self.modalities if modalities is None else list(modalities)
        unknown = [n for n in names if n not in self.blocks]
        if unknown:
            raise DatasetError(f"modalities: unknown {unknown}, expected some of {self.modalities}")
        n = self.A_return.shape[1]
        start = np.vstack([self.start_blocks[m][:, :n] for m in names])
        middle = np.vstack([self.return_start_blocks[m] for m in names])
        end = middle + np.vstack([self.return_blocks[m] for m in names])
        keep = np.r_[self.valid[:n], self.valid[:n] | self.return_valid, self.return_valid]
        states = np.hstack([start, middle, end])[:, keep]
        if states.shape[1] == 0:
            raise DatasetError("valid: no valid babbled state to infer from (babble again)")
        return np.unique(states, axis=1)

    def actions(self, include_return: bool = False) -> np.ndarray:
        """A (Eq. 6), with the return strokes' -v appended when ``include_return``."""
        return np.hstack([self.A, self.A_return]) if include_return else self.A

    def rows(self, modality: str) -> slice:
        """Where ``modality``'s rows sit in S() (all modalities, in order)."""
        start = 0
        for name in self.modalities:
            n = self.blocks[name].shape[0]
            if name == modality:
                return slice(start, start + n)
            start += n
        raise DatasetError(f"modality: unknown {modality!r}, expected one of {self.modalities}")

    # -- combining ---------------------------------------------------------------------
    def merge(self, other: SensorimotorDataset) -> SensorimotorDataset:
        """The columns of both datasets (of the same robot, modalities and duration)."""
        if other.joint_names != self.joint_names:
            raise DatasetError(f"joint_names: cannot merge datasets of other joints ({other.joint_names})")
        if not (
            np.array_equal(other.joint_lower, self.joint_lower) and np.array_equal(other.joint_upper, self.joint_upper)
        ):
            raise DatasetError("joint_lower/joint_upper: cannot merge datasets with other joint limits")
        if other.modalities != self.modalities:
            raise DatasetError(f"blocks: cannot merge modalities {other.modalities} into {self.modalities}")
        for name in self.modalities:
            if other.blocks[name].shape[0] != self.blocks[name].shape[0]:
                raise DatasetError(f"blocks[{name!r}]: cannot merge blocks of different sizes")
        if other.duration != self.duration:
            raise DatasetError(f"duration: cannot merge primitives of {other.duration} s into {self.duration} s")
        if bool(other.return_blocks) != bool(self.return_blocks):
            raise DatasetError("return_blocks: one dataset has return strokes and the other not")
        # Where the strokes started is kept only when both record it alike (returns' too).
        starts = (
            self.has_starts and other.has_starts and bool(self.return_start_blocks) == bool(other.return_start_blocks)
        )
        return SensorimotorDataset(
            blocks={n: np.hstack([self.blocks[n], other.blocks[n]]) for n in self.modalities},
            A=np.hstack([self.A, other.A]),
            joint_names=self.joint_names,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            duration=self.duration,
            normalisation={**other.normalisation, **self.normalisation},
            valid=np.r_[self.valid, other.valid],
            return_blocks={n: np.hstack([self.return_blocks[n], other.return_blocks[n]]) for n in self.return_blocks},
            A_return=np.hstack([self.A_return, other.A_return]),
            return_valid=np.r_[self.return_valid, other.return_valid],
            provenance=self.provenance + other.provenance,
            start_blocks={n: np.hstack([self.start_blocks[n], other.start_blocks[n]]) for n in self.modalities}
            if starts
            else {},
            return_start_blocks={
                n: np.hstack([self.return_start_blocks[n], other.return_start_blocks[n]])
                for n in self.return_start_blocks
            }
            if starts and self.return_start_blocks
            else {},
        )

    def only_valid(self) -> SensorimotorDataset:
        """The columns whose every sensed modality was valid at both samples."""
        keep, keep_ret = self.valid, self.return_valid
        return SensorimotorDataset(
            blocks={n: b[:, keep] for n, b in self.blocks.items()},
            A=self.A[:, keep],
            joint_names=self.joint_names,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            duration=self.duration,
            normalisation=self.normalisation,
            return_blocks={n: b[:, keep_ret] for n, b in self.return_blocks.items()},
            A_return=self.A_return[:, keep_ret],
            provenance=self.provenance,
            start_blocks={n: b[:, keep] for n, b in self.start_blocks.items()},
            return_start_blocks={n: b[:, keep_ret] for n, b in self.return_start_blocks.items()},
        )

    def first(self, n: int) -> SensorimotorDataset:
        """The first ``n`` primitives (and their return strokes): what babbling the same seed
        for only ``n`` primitives records, since primitive i's magnitudes and the simulation
        up to t0_i + d do not depend on what comes after (a test checks it bit for bit)."""
        if int(n) != n or not 1 <= n <= self.N:
            raise DatasetError(f"n: expected a whole number in [1, N = {self.N}], got {n!r}")
        n = int(n)
        r = min(n, self.A_return.shape[1])
        provenance = [{**p, "n": n, "first_of": p.get("n", self.N)} for p in self.provenance[:1]] + self.provenance[1:]
        return SensorimotorDataset(
            blocks={k: b[:, :n] for k, b in self.blocks.items()},
            A=self.A[:, :n],
            joint_names=self.joint_names,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            duration=self.duration,
            normalisation=self.normalisation,
            valid=self.valid[:n],
            return_blocks={k: b[:, :r] for k, b in self.return_blocks.items()},
            A_return=self.A_return[:, :r],
            return_valid=self.return_valid[:r],
            provenance=provenance,
            start_blocks={k: b[:, :n] for k, b in self.start_blocks.items()},
            return_start_blocks={k: b[:, :r] for k, b in self.return_start_blocks.items()},
        )

    @staticmethod
    def concatenate(parts: Sequence[SensorimotorDataset], provenance: list[dict]) -> SensorimotorDataset:
        """The columns of ``parts`` in order, as one dataset (babbling in segments: each part's
        return strokes follow its primitives, so every part but the last must have all of
        them, or the return columns would no longer be primitive i's)."""
        if not parts:
            raise DatasetError("parts: expected at least one dataset")
        head = parts[0]
        for k, part in enumerate(parts):
            if part.modalities != head.modalities or part.joint_names != head.joint_names:
                raise DatasetError(f"parts[{k}]: expected the modalities {head.modalities} and joints of parts[0]")
            if part.duration != head.duration or part.normalisation != head.normalisation:
                raise DatasetError(f"parts[{k}]: expected the duration and normalisation of parts[0]")
            if k < len(parts) - 1 and part.A_return.shape[1] != part.N:
                raise DatasetError(f"parts[{k}]: expected a return stroke for each of its {part.N} primitives")
        cat = lambda get: np.concatenate([get(p) for p in parts], axis=-1)  # noqa: E731
        return SensorimotorDataset(
            blocks={m: cat(lambda p, m=m: p.blocks[m]) for m in head.modalities},
            A=cat(lambda p: p.A),
            joint_names=head.joint_names,
            joint_lower=head.joint_lower,
            joint_upper=head.joint_upper,
            duration=head.duration,
            normalisation=head.normalisation,
            valid=cat(lambda p: p.valid),
            return_blocks={m: cat(lambda p, m=m: p.return_blocks[m]) for m in head.return_blocks},
            A_return=cat(lambda p: p.A_return),
            return_valid=cat(lambda p: p.return_valid),
            provenance=provenance,
            start_blocks={m: cat(lambda p, m=m: p.start_blocks[m]) for m in head.start_blocks}
            if all(p.has_starts for p in parts)
            else {},
            return_start_blocks={m: cat(lambda p, m=m: p.return_start_blocks[m]) for m in head.return_start_blocks}
            if all(p.return_start_blocks for p in parts)
            else {},
        )

    def equals(self, other: SensorimotorDataset) -> bool:
        """Bit-for-bit equality of every array and field."""
        if not isinstance(other, SensorimotorDataset):
            return False
        same = (
            self.modalities == other.modalities
            and self.joint_names == other.joint_names
            and self.duration == other.duration
            and self.normalisation == other.normalisation
            and self.provenance == other.provenance
            and set(self.return_blocks) == set(other.return_blocks)
            and set(self.start_blocks) == set(other.start_blocks)
            and set(self.return_start_blocks) == set(other.return_start_blocks)
        )
        arrays = [
            (self.A, other.A),
            (self.A_return, other.A_return),
            (self.valid, other.valid),
            (self.return_valid, other.return_valid),
            (self.joint_lower, other.joint_lower),
            (self.joint_upper, other.joint_upper),
        ]
        arrays += [(self.blocks[n], other.blocks[n]) for n in self.modalities if n in other.blocks]
        arrays += [
            (self.return_blocks[n], other.return_blocks[n]) for n in self.return_blocks if n in other.return_blocks
        ]
        arrays += [(self.start_blocks[n], other.start_blocks[n]) for n in self.start_blocks if n in other.start_blocks]
        arrays += [
            (self.return_start_blocks[n], other.return_start_blocks[n])
            for n in self.return_start_blocks
            if n in other.return_start_blocks
        ]
        return same and all(a.shape == b.shape and np.array_equal(a, b) for a, b in arrays)

    # -- files ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Writes an .npz (atomically: an interrupted save leaves the previous file)."""
        arrays = {
            "schema_version": np.array(SCHEMA_VERSION),
            "modalities": np.array(self.modalities, dtype=str),
            "A": self.A,
            "A_return": self.A_return,
            "valid": self.valid,
            "return_valid": self.return_valid,
            "joint_names": np.array(self.joint_names, dtype=str),
            "joint_lower": self.joint_lower,
            "joint_upper": self.joint_upper,
            "duration": np.array(self.duration),
            "normalisation_json": np.array(json.dumps(self.normalisation, sort_keys=True)),
            "provenance_json": np.array(json.dumps(self.provenance, sort_keys=True)),
            "has_return": np.array(bool(self.return_blocks)),
            "has_starts": np.array(self.has_starts),
            "has_return_starts": np.array(bool(self.return_start_blocks)),
        }
        for i, name in enumerate(self.modalities):
            arrays[f"block_{i}"] = self.blocks[name]
            if self.return_blocks:
                arrays[f"return_block_{i}"] = self.return_blocks[name]
            if self.has_starts:
                arrays[f"start_block_{i}"] = self.start_blocks[name]
            if self.return_start_blocks:
                arrays[f"return_start_block_{i}"] = self.return_start_blocks[name]
        return write_atomic(path, lambda f: np.savez(f, **arrays), mode="wb")

    @staticmethod
    def load(path: str | Path) -> SensorimotorDataset:
        """Reads a dataset written by :meth:`save`; a one-line DatasetError naming the file
        and the field if it cannot."""
        f = NpzFields(path, "dataset")
        if "schema_version" not in f:
            raise DatasetError(f.where + "schema_version missing (not a drake_mmimit dataset)")
        version = f.read("schema_version", whole_number)
        if version != SCHEMA_VERSION:
            why = " (written before datasets kept where each stroke started: babble again)" if version == 2 else ""
            raise DatasetError(f.where + f"schema_version: expected {SCHEMA_VERSION}, got {version}{why}")
        names = f.read("modalities", strings)
        has_return = f.read("has_return", flag)
        has_starts, has_return_starts = f.read("has_starts", flag), f.read("has_return_starts", flag)
        try:
            return SensorimotorDataset(
                blocks={n: f.read(f"block_{i}", numbers) for i, n in enumerate(names)},
                A=f.read("A", numbers),
                joint_names=f.read("joint_names", strings),
                joint_lower=f.read("joint_lower", numbers),
                joint_upper=f.read("joint_upper", numbers),
                duration=f.read("duration", number),
                normalisation=f.read("normalisation_json", json_value),
                valid=f.read("valid", flags),
                return_blocks={n: f.read(f"return_block_{i}", numbers) for i, n in enumerate(names)}
                if has_return
                else {},
                A_return=f.read("A_return", numbers),
                return_valid=f.read("return_valid", flags),
                provenance=f.read("provenance_json", json_value),
                start_blocks={n: f.read(f"start_block_{i}", numbers) for i, n in enumerate(names)}
                if has_starts
                else {},
                return_start_blocks={n: f.read(f"return_start_block_{i}", numbers) for i, n in enumerate(names)}
                if has_return_starts
                else {},
            )
        except DatasetError as e:
            raise f.error(e) from None


def _matrix(value, name: str) -> np.ndarray:
    m = np.asarray(value, dtype=float)
    if m.ndim != 2:
        raise DatasetError(f"{name}: expected a matrix (rows x N), got shape {m.shape}")
    return m
